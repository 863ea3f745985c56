"""The gallery's regenerate functions beyond water at rest: each rebuilds one case's figures and
numbers from the code that makes them elsewhere, so a gallery figure is the figure of the
command the page names.

- :func:`surge_comparison`, :func:`gate_comparison`, :func:`impact_comparison`: the runs of
  ``sphvof compare SCENE``
  (the run cache, ``compare.runs``) and its report (``compare.report.build``, in a temporary
  folder), of which the page keeps the figures and tables it holds;
- :func:`repulsive_force`: ``docs/examples/repulsive_force_fig1.py`` (analytic);
- :func:`replenishment_table`: ``docs/examples/sluice_table3.py``, SPH and VOF, in the run cache;
- :func:`cost_study`: ``sphvof study cost`` (``sphvof.study.cost.run_cost``, in a temporary
  folder): its Pareto chart and tables;
- :func:`stability_study`: ``sphvof study stability`` (``sphvof.study.stability.run_suite``):
  its series figure and its pass/fail table.

Each takes the data folder to write, the case's scene and ``--set`` overrides (``docs/gallery/
cases.toml``: ``set`` and, with ``quick``, its coarse ones), ``quick``, the run cache and a
``say`` callable, and returns the body of ``numbers.json`` (``sphvof.docs.gallery.read_numbers``).
"""
from __future__ import annotations

import importlib.util
import math
import shutil
import tempfile
from pathlib import Path

MADE_BY = "sphvof docs --gallery"
EXAMPLES = Path(__file__).resolve().parent.parent.parent / "docs" / "examples"


def _root(runs) -> Path:
    from compare.runs import CACHE
    return Path(runs) if runs is not None else CACHE


def _sets(overrides) -> list[str]:
    return [f"--set {o}" for o in overrides]


def _table(title: str, header, rows) -> dict:
    return {"caption": title, "columns": [str(h) for h in header],
            "rows": [[str(v) for v in r] for r in rows]}


FIGURE_BYTES = 250_000      # a committed figure stays below this (tests/test_docs.py: 300 kB)


def copy_figure(src: Path, dst: Path) -> None:
    """Copy a PNG into a gallery folder; one larger than :data:`FIGURE_BYTES` (a dense field at
    full resolution) is stored with a 256-colour palette instead, which keeps the figure and
    divides its size by two to four."""
    shutil.copy2(src, dst)
    if Path(dst).stat().st_size > FIGURE_BYTES:
        from PIL import Image
        with Image.open(src) as im:
            im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(dst, optimize=True)


def _example(name: str):
    """A script of docs/examples imported as a module (its ``main`` is not run)."""
    path = EXAMPLES / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"sphvof_docs_example_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ----------------------------------------------------------------------------------------------
# sphvof compare SCENE
# ----------------------------------------------------------------------------------------------
def _compare(folder: Path, scene_name: str, overrides, quick: bool, runs, say, keep) -> dict:
    """Run (or reuse) both solvers as ``sphvof compare`` does, build its report in a temporary
    folder and copy the figures ``keep(names)`` chooses into ``folder``; return (scene, cell,
    summary, the runs' records, the copied figures)."""
    from compare import runs as cache
    from compare.commands import ensure_both
    from compare.report import build

    from .gallery import run_record
    root = _root(runs)
    scene = cache.compare_scene(scene_name, overrides=list(overrides))
    cell = cache.default_cell(scene)
    if quick:      # one after the other: a coarse pair is too small to gain from running both at once
        sph, _ = cache.ensure_sph(scene, root, say=say, made_by=MADE_BY)
        foam, _ = cache.ensure_foam(scene, cell, root, np=1, say=say, made_by=MADE_BY)
    else:          # as sphvof compare: both at once where both must run, VOF on the free cores
        sph, foam, *_ = ensure_both(scene, cell, root, np=None, say=say, force=False)
    command = " ".join(["sphvof compare", scene_name] + _sets(overrides))
    with tempfile.TemporaryDirectory(prefix="sphvof-gallery-") as work:
        summary = build(sph, foam, Path(work) / "report", say=lambda s: None, scene=scene)
        figures = Path(work) / "report" / "figures"
        kept = keep(sorted(p.name for p in figures.glob("*.png")))
        folder.mkdir(parents=True, exist_ok=True)
        for name in kept:
            copy_figure(figures / name, folder / name)
    records = [run_record("SPH", command, Path(sph)), run_record("VOF", command, Path(foam))]
    return {"scene": scene, "cell": cell, "summary": summary, "runs": records, "figures": kept}


def _report_table(summary: dict, starts: str) -> dict | None:
    from compare.report import tables
    for title, header, rows in tables(summary):
        if title.startswith(starts):
            return _table(title, header, rows)
    return None


def _resolution(scene, cell: float) -> str:
    return (f"SPH dx = {scene.numerics.dx:g} m, VOF cell = {cell:g} m, "
            f"{scene.numerics.end_time:g} s")


def surge_comparison(folder: Path, scene_name: str, overrides=(), quick: bool = False,
                         runs: Path | None = None, say=print) -> dict:
    """The dam break of ``sphvof compare``: Martin & Moyce's front (raw and delayed by
    the kind module's ``FRONT_TIME_SHIFT`` in T) and column height against both solvers, the
    snapshots cropped to the water, the free-surface overlays with their score, the tables of
    deviations and discrepancies."""
    import importlib

    from compare.postprocess import kind_of
    from scenes import load_scene
    # the delay of the simulated front is the kind's (compare/<kind>.py), as in its report
    FRONT_TIME_SHIFT = importlib.import_module(
        f"compare.{kind_of(load_scene(scene_name, overrides=list(overrides)))}").FRONT_TIME_SHIFT
    times = []

    def keep(names):
        snaps = sorted((n for n in names if n.startswith("snapshot_t")),
                       key=lambda n: float(n.removeprefix("snapshot_t").removesuffix(".png")))
        times.extend(float(n.removeprefix("snapshot_t").removesuffix(".png")) for n in snaps)
        return [n for n in ("martin_moyce.png", "free_surface.png") if n in names] + snaps

    c = _compare(folder, scene_name, overrides, quick, runs, say, keep)
    s = c["summary"]
    tabs = [t for t in (_report_table(s, "Martin & Moyce"), _report_table(s, "Free surface"),
                        _report_table(s, "Discrepancies"), _report_table(s, "Run costs")) if t]
    captions = {
        "martin_moyce.png": "Left: the surge front z/L against T = t sqrt(2g/L), both solvers (solid) "
                            f"and delayed by T = {FRONT_TIME_SHIFT:g} (dashed), against Martin & Moyce "
                            "(1952). Right: the residual column height eta/(2L) against tau = t sqrt(g/L).",
        "free_surface.png": "The free-surface elevation of both solvers at the snapshot times, with the "
                            "agreement S (the shared area over the union) and the RMSE.",
    }
    figures = [{"file": n, "caption": captions[n]} for n in c["figures"] if n in captions]
    figures += [{"file": n, "caption": f"t = {t:g} s: SPH particles by speed, VOF alpha.water and VOF speed "
                                       "(alpha.water >= 1/2), cropped to where the water is in the "
                                       "snapshots."}
                for n, t in zip([n for n in c["figures"] if n.startswith("snapshot_t")], times)]
    return {"runs": c["runs"], "resolution": _resolution(c["scene"], c["cell"]), "tables": tabs,
            "figures": figures,
            "notes": [f"The delayed front is the simulated front compared at T + {FRONT_TIME_SHIFT:g} "
                      "(the Lethe project's dam-break example; docs/compare.md states why).",
                      "Lag against Martin & Moyce: n/a (the records have no uniform time series to "
                      "lag); the table shows '-'."]}


def gate_comparison(folder: Path, scene_name: str, overrides=(), quick: bool = False,
                      runs: Path | None = None, say=print) -> dict:
    """The sluice gate of ``sphvof compare``: the paper's views (the model, Fig. 5; speed and
    pressure at its times, Fig. 6, panels stacked; vectors, Fig. 7; section histories, Figs. 8-9)
    for both solvers, the force on the gate, and the hydraulics tables."""
    order = ["model.png", "sph_speed.png", "vof_speed.png", "sph_pressure.png", "vof_pressure.png",
             "sph_vectors.png", "vof_vectors.png", "history_x61_x65.png", "history_x85_x105.png",
             "gate_force.png"]
    c = _compare(folder, scene_name, overrides, quick, runs, say,
                 lambda names: [n for n in order if n in names])
    captions = {
        "model.png": "The model at t = 0 with its sections (the paper's Fig. 5).",
        "sph_speed.png": "SPH: fluid speed at the paper's times (its Fig. 6), cropped to the water.",
        "vof_speed.png": "VOF: speed of the cells with alpha.water >= 1/2 at the paper's times (its Fig. 6).",
        "sph_pressure.png": "SPH: gauge pressure at the paper's times (its Fig. 6).",
        "vof_pressure.png": "VOF: gauge pressure at the paper's times (its Fig. 6).",
        "sph_vectors.png": "SPH: velocity vectors (1 m bins) at 7.5 and 8.5 s (the paper's Fig. 7).",
        "vof_vectors.png": "VOF: velocity vectors (1 m bins) at 7.5 and 8.5 s (the paper's Fig. 7).",
        "history_x61_x65.png": "Section-mean velocity at x = 61 and 65 m, both solvers, the paper's values "
                               "as circles (its Fig. 8).",
        "history_x85_x105.png": "Section-mean velocity at x = 85 and 105 m (the paper's Fig. 9).",
        "gate_force.png": "The water's horizontal force on the gate per metre of width, both solvers, and "
                          "the closed form at rest rho0 g (H - y_lip)^2 / 2 (compare.sluice.gate_force).",
    }
    from compare.report import tables
    tabs = [_table(*t) for t in tables(c["summary"]) if t[0].startswith("Sluice gate")]
    return {"runs": c["runs"], "resolution": _resolution(c["scene"], c["cell"]), "tables": tabs,
            "figures": [{"file": n, "caption": captions[n]} for n in c["figures"]]}


def impact_comparison(folder: Path, scene_name: str, overrides=(), quick: bool = False,
                      runs: Path | None = None, say=print) -> dict:
    """A scene of kind ``wall_impact`` in ``sphvof compare``: both solvers' wall sensors against
    the experiment's records (``compare.wall_impact``) and against each other, the snapshots."""
    c = _compare(folder, scene_name, overrides, quick, runs, say,
                 lambda names: [n for n in names if n in ("wall_impact.png", "sensors.png")
                                or n.startswith("snapshot_t")])
    # the site keeps every page's images in one folder: the snapshots under names of their own
    for k, n in enumerate(c["figures"]):
        if n.startswith("snapshot_t"):
            (folder / n).rename(folder / f"impact_{n}")
            c["figures"][k] = f"impact_{n}"
    s = c["summary"]
    label = s["scene"]["reference"]
    captions = {
        "wall_impact.png": f"Each sensor's record, SPH (solid) and VOF (dashed) at their own rates, "
                           f"against {label}'s digitised points: p / (rho g L) against t (g / L)^1/2, "
                           "L = 0.6 m; the legend gives each record's peak and impulse ratio to the "
                           "experiment's and its RMS difference.",
        "sensors.png": "The same records in SI, SPH against VOF, each impact event shaded.",
    }
    figures = [{"file": n, "caption": captions[n]} for n in c["figures"] if n in captions]
    figures += [{"file": n, "caption": f"t = {n.removeprefix('impact_snapshot_t').removesuffix('.png')} s: "
                                       "SPH particles by speed, VOF alpha.water and VOF speed."}
                for n in c["figures"] if n.startswith("impact_snapshot_t")]
    tabs = [t for t in (_report_table(s, f"Wall sensors against {label}"),
                        _report_table(s, "Wall sensors (compare.sensors"),
                        _report_table(s, "Run costs")) if t]
    return {"runs": c["runs"], "resolution": _resolution(c["scene"], c["cell"]), "tables": tabs,
            "figures": figures}


# ----------------------------------------------------------------------------------------------
# the paper's Fig. 1 and Table 3 (docs/examples)
# ----------------------------------------------------------------------------------------------
RATIOS = (0.6, 0.7, 0.8, 0.9, 1.0, 1.1)


def repulsive_force(folder: Path, scene_name: str | None = None, overrides=(), quick: bool = False,
                    runs: Path | None = None, say=print) -> dict:
    """The paper's Fig. 1 from ``docs/examples/repulsive_force_fig1.py`` (analytic: the same at
    every resolution), and the force of the two exponent pairs at a few distances."""
    import datetime

    import numpy as np

    from scenes import code_version
    ex = _example("repulsive_force_fig1")
    folder.mkdir(parents=True, exist_ok=True)
    ex.plot(folder / "repulsive_force.png")
    pairs = [(4, 2), (12, 4)]
    rows = []
    for q in RATIOS:
        rows.append([f"{q:g}"] + [f"{float(ex.force(np.array([q * ex.R0]), ex.D, ex.R0, n1, n2)[0]):.4g}"
                                  for n1, n2 in pairs])
    created = datetime.date.today().isoformat()
    return {"runs": [{"label": "Eq. 6", "command": "python docs/examples/repulsive_force_fig1.py",
                      "code_version": code_version(), "date": created, "status": "ok", "wall_seconds": 0.0}],
            "resolution": "analytic (the solver's pair function on 301 distances)",
            "tables": [_table(f"PB r = D[(r0/r)^n1 - (r0/r)^n2], D = {ex.D:g}, r0 = {ex.R0:g}",
                              ["r / r0"] + [f"n1 = {a}, n2 = {b}" for a, b in pairs], rows)],
            "figures": [{"file": "repulsive_force.png",
                         "caption": "The repulsive force of Eq. 6 against distance for n1 = 2..12 (the paper's "
                                    "Fig. 1); the paper's pair (4, 2) and Liu & Liu's (12, 4) in bold."}]}


def replenishment_table(folder: Path, scene_name: str, overrides=(), quick: bool = False,
                        runs: Path | None = None, say=print) -> dict:
    """The paper's Table 3 from ``docs/examples/sluice_table3.py``: lambda for the seven baffle
    layouts, SPH and VOF (the scene with ``overrides``; its numerics.dx and numerics.vof_cell)."""
    from compare.runs import default_cell

    from scenes import load_scene

    from .gallery import run_record
    ex = _example("sluice_table3")
    if scene_name != ex.SCENE:
        raise ValueError(f"scene {scene_name!r}: the Table 3 example runs {ex.SCENE!r}; allowed: {ex.SCENE}")
    root = _root(runs)
    scene = load_scene(scene_name, overrides=list(overrides))
    tables, records = {}, []
    command = " ".join(["python docs/examples/sluice_table3.py"] + _sets(overrides))
    for solver, label in (("sph", f"SPH, dx = {scene.numerics.dx:g} m"),
                          ("foam", f"VOF, cell = {default_cell(scene):g} m")):
        rows, folders = ex.table(solver, overrides, root, np=1, say=say, made_by=MADE_BY)
        tables[label] = rows
        records += [run_record(f"{label.split(',')[0]} {r['layout']}", command + f" --solver {solver}", f)
                    for r, f in zip(rows, folders)]
    folder.mkdir(parents=True, exist_ok=True)
    ex.plot(tables, folder / "table3.png")
    (sph_label, sph), (vof_label, vof) = tables.items()
    f = lambda v, d: "-" if not math.isfinite(v) else f"{v:.{d}f}"
    rows = [[a["layout"], f(a["inflow_m2"], 1), f(a["gate_outflow_m2"], 1), f(a["lambda_percent"], 2),
             f(b["inflow_m2"], 1), f(b["gate_outflow_m2"], 1), f(b["lambda_percent"], 2),
             f"{a['paper_lambda_percent']:.2f}"] for a, b in zip(sph, vof)]
    return {"runs": records,
            "resolution": f"{sph_label}; {vof_label}; {scene.numerics.end_time:g} s",
            "tables": [_table(f"Replenishment efficiency lambda = Q_baffle / Q_gate (Eq. 7), t = 0-"
                              f"{scene.numerics.end_time:g} s",
                              ["holes", "SPH through baffle [m^2]", "SPH through gate [m^2]", "SPH lambda [%]",
                               "VOF through baffle [m^2]", "VOF through gate [m^2]", "VOF lambda [%]",
                               "paper lambda [%]"], rows)],
            "figures": [{"file": "table3.png",
                         "caption": "lambda per baffle hole layout: SPH, VOF and the paper's Table 3."}],
            "notes": ["The paper's inflow and outflow columns look like sums over its output steps, "
                      "not volumes: compare the ratio lambda."]}


# ----------------------------------------------------------------------------------------------
# the studies
# ----------------------------------------------------------------------------------------------
def _study_records(runs_list, command: str) -> list[dict]:
    from .gallery import run_record
    return [run_record(r["label"], command, Path(r["folder"]) / "run") for r in runs_list]


def cost_study(folder: Path, scene_name: str, overrides=(), quick: bool = False,
               runs: Path | None = None, say=print, levels: int = 4, options: bool = True,
               preset: str | None = None) -> dict:
    """``sphvof study cost SCENE [--preset PRESET]`` (the ladder from the scene's
    ``[report.cost]``, which ``overrides`` may change): the Pareto chart, the tables of levels,
    orders, wall loads and options, and the finest levels' sensor records."""
    from sphvof.study.cost import CONV_COLS, LEVEL_COLS, OPTION_COLS, WALL_LOAD_COLS, fmt, make_plan, run_cost
    plan, scene = make_plan(scene_name, preset=preset, overrides=tuple(overrides), levels=levels,
                            options=options)
    with tempfile.TemporaryDirectory(prefix="sphvof-gallery-") as work:
        s = run_cost(plan, scene, Path(work) / "study", _root(runs), quiet=True)
        folder.mkdir(parents=True, exist_ok=True)
        # the site keeps every page's images in one folder: a preset's page names its own
        tag = f"_{preset}" if preset else ""
        pareto_png, loads_png = f"pareto{tag}.png", f"finest_sensors{tag}.png"
        copy_figure(Path(work) / "study" / "pareto.png", folder / pareto_png)
        if (Path(work) / "study" / "wall_loads.png").is_file():
            copy_figure(Path(work) / "study" / "wall_loads.png", folder / loads_png)
        else:
            loads_png = None

    def table(title, rows, cols):
        return _table(title, [c[1] for c in cols], [[fmt(r.get(c[0]), c[2]) for c in cols] for r in rows])
    tabs = [table(f"Resolution ladders ({plan.levels} levels, {plan.end_time:g} s simulated)", s["levels"],
                  LEVEL_COLS),
            table("Observed order and GCI (three finest levels)", s["convergence"], CONV_COLS)]
    if s["wall_loads"]:
        tabs.append(table("Wall loads at the finest levels", s["wall_loads"], WALL_LOAD_COLS))
    if s["options"]:
        tabs.append(table(f"SPH options at dx = {plan.option_dx * 1000:g} mm", s["options"], OPTION_COLS))
    command = " ".join(["sphvof study cost", scene_name] + ([f"--preset {preset}"] if preset else [])
                       + _sets(overrides)
                       + ([f"--levels {levels}"] if levels != 4 else []) + ([] if options else ["--no-options"]))
    ladder = lambda solver: ", ".join(f"{v * 1000:g}" for v in plan.ladder(solver))
    notes = [] if s["options"] else ["No option sweep in this regeneration (--no-options)."]
    return {"runs": _study_records(s["runs"], command),
            "resolution": f"SPH dx {ladder('sph')} mm; VOF cell {ladder('foam')} mm; {plan.end_time:g} s",
            "tables": tabs,
            "figures": [{"file": pareto_png,
                         "caption": f"{s['metric']} against the wall time of each run: both ladders, the SPH "
                                    "options and the Pareto front (docs/studies.md)."}]
                       + ([{"file": loads_png,
                            "caption": "Each wall sensor's record at the finest SPH and VOF levels, at their own "
                                       "rates, the impact event shaded (the impulses over VOF's event)."}]
                          if loads_png else []),
            "notes": notes}


def stability_study(folder: Path, scene_name: str | None = None, overrides=(), quick: bool = False,
                    runs: Path | None = None, say=print) -> dict:
    """``sphvof study stability`` (``quick``: its own low-resolution subset, ``--quick``): the
    energy and density series and the pass/fail table of every case."""
    from sphvof.study.stability import run_suite
    if overrides:
        raise ValueError("the stability suite's cases are its own (sphvof/study/stability_cases.toml); "
                         "allowed: no set or quick overrides")
    with tempfile.TemporaryDirectory(prefix="sphvof-gallery-") as work:
        s = run_suite(Path(work) / "suite", _root(runs), quick=quick, quiet=True)
        folder.mkdir(parents=True, exist_ok=True)
        files = [n for n in ("stability_series.png", "wall_exponents.png") if (Path(work) / "suite" / n).is_file()]
        for n in files:
            copy_figure(Path(work) / "suite" / n, folder / n)
    captions = {"stability_series.png": "Left: the hydrostatic tank's total energy (kinetic, potential and "
                                        "elastic) against time, over M g H, with its bound. Right: the 99th "
                                        "percentile of |rho/rho0 - 1| of every SPH case.",
                "wall_exponents.png": "The repulsive wall's exponents: bed disorder, particles at or beyond "
                                      "the wall, bed pressure noise, (12, 4) against (4, 2)."}
    rows = [[r["case"], r["setup"], r["verdict"], r.get("checks", ""), r.get("note", "").strip() or "-"]
            for r in s["rows"]]
    n_fail = sum(r["verdict"] == "FAIL" for r in s["rows"])
    command = "sphvof study stability" + (" --quick" if quick else "")
    from sphvof.study.cost import fmt
    from sphvof.study.stability import SWEEP_COLS, sweep_rows
    sweep = [[fmt(r.get(k), f) for k, _, f in SWEEP_COLS] for r in sweep_rows(s["rows"])]
    return {"runs": _study_records(s["runs"], command),
            "resolution": "the suite's low-resolution subset (--quick)" if quick else
                          "the suite's own resolutions (sphvof/study/stability_cases.toml)",
            "tables": [_table(f"Stability suite: {len(rows)} cases, {n_fail} failed",
                              ["case", "set-up", "verdict", "criteria (value vs bound)", "note"], rows)]
                      + ([_table(f"Dam-break sweep: {len(sweep)} runs", [c[1] for c in SWEEP_COLS], sweep)]
                         if sweep else []),
            "figures": [{"file": n, "caption": captions[n]} for n in files]}
