"""The post-processing of each scene kind: what a scene's runs get beyond the solvers' outputs.

A scene names its kind in ``[report] kind``. Kind ``K`` is implemented by the module
``compare/K.py``, which declares it as a :class:`PostProcessing` named ``POST_PROCESSING``; the
package is walked for them (:func:`kinds`), so a new kind is one new module. ``sphvof run``
(:func:`after_run`), the comparison report
(``compare.report.build``) and the cost study (``sphvof.study.cost``) ask :func:`of` for the
scene's post-processing; none of them looks at a scene's name or a data set's, so a user's scene
of a kind gets what the built-in scene of that kind gets.

A kind needs parts of the scene (named sections, a reference data set, a gate): its
``missing(scene)`` says in one line what is missing, and the post-processing is then skipped
with that line. Each part of a kind is optional (None where the kind has none):

- ``after_run(scene, run, solver, say)``: after ``sphvof run``, writes into the run folder;
- ``compare(scene, sph, vof, series_sph, series_vof, reference, figures)``: a
  :class:`ReportSection` of the comparison report (``sph``/``vof``: the opened runs,
  ``series_*``: their sampled series, ``reference``: the experiment's series);
- ``experiment_error(series, scene)``: the cost study's error against the experiment of a
  ``{"t", "front", "height"}`` series (``e_exp``, ``front_dev_max``, ``front_dev_max_delayed``,
  ``height_dev_max``), with
  ``experiment`` naming that error in the study's figure;
- ``vof_report(case, scene)``: the experiment's deviations of one interFoam case (the VOF
  benchmark).
"""
from __future__ import annotations

import functools
import importlib
import pkgutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional


@functools.cache
def kinds() -> list[str]:
    """Every kind with a post-processing: the modules of this package declaring POST_PROCESSING
    (found by their source, so that listing them imports none)."""
    root = Path(__file__).parent
    return sorted(info.name for info in pkgutil.iter_modules([str(root)])
                  if "\nPOST_PROCESSING = " in (root / f"{info.name}.py").read_text())


@dataclass(frozen=True)
class ReportSection:
    """A kind's part of the comparison report."""
    key: str                                  # its key in summary.json and in the figures
    data: dict                                # its numbers (summary.json)
    figures: list[str]                        # its figures' file names in the report's figures/
    tables: list = field(default_factory=list)    # (title, header, rows) of its tables
    heading: str | None = None                # a heading over its figures (None: they follow the series)
    alt: str = ""                             # its figures' alternative text (default: the key)


@dataclass(frozen=True)
class PostProcessing:
    kind: str
    missing: Callable[..., Optional[str]]
    after_run: Optional[Callable[..., Optional[dict]]] = None
    compare: Optional[Callable[..., Optional[ReportSection]]] = None
    experiment_error: Optional[Callable[..., dict]] = None
    experiment: str = ""
    vof_report: Optional[Callable[..., dict]] = None


def needs(parts: list[str]) -> str | None:
    """A kind's ``missing`` line from the parts a scene lacks: "it needs a, b and c" (None: none)."""
    if not parts:
        return None
    return "it needs " + (", ".join(parts[:-1]) + " and " + parts[-1] if len(parts) > 1 else parts[0])


def kind_of(scene) -> str:
    return scene.report.kind


def of(scene) -> PostProcessing | None:
    """The post-processing of the scene's kind (None for kind ``none``)."""
    kind = kind_of(scene)
    if kind == "none":
        return None
    post = getattr(importlib.import_module(f"{__package__}.{kind}"), "POST_PROCESSING", None)
    if post is None or post.kind != kind:    # validated: a kind of kinds()
        raise LookupError(f"report.kind {kind!r}: compare/{kind}.py declares no POST_PROCESSING of that kind")
    return post


def usable(scene) -> tuple[PostProcessing | None, str | None]:
    """(the post-processing, None) when the scene has all it needs; (None, the reason in one
    line) when its kind needs what the scene lacks; (None, None) for kind ``none``."""
    post = of(scene)
    if post is None:
        return None, None
    why = post.missing(scene)
    if why:
        return None, f"{post.kind} report skipped: {why}"
    return post, None


def after_run(scene, run: Path, solver: str, say=print) -> dict | None:
    """What ``sphvof run`` does after a run: the kind's report into the run folder, or one line
    saying why the scene does not get it."""
    post, why = usable(scene)
    if why:
        say(why)
    if post is None or post.after_run is None:
        return None
    return post.after_run(scene, Path(run), solver, say)
