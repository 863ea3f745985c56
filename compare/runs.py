"""The run cache, one for every command: ``sphvof compare``, the studies (``sphvof study``) and
the validation gallery (``sphvof docs --gallery``) run what is missing and reuse what is on disk,
so a run one of them made is reused by the others.

Layout (``ROOT`` is :data:`CACHE`, ``runs/cache``, unless a command's ``--cache`` says otherwise)::

    ROOT/<scene>[_<preset>]/sph/<key>/
    ROOT/<scene>/foam/<key>/       (VOF runs of every preset: see the key)
        run/          the solver's output folder (sph.output.run_sph, foam_cases.run_scene)
        record.json   how the run was made (:func:`record`): solver, resolution, status, the wall
                      time of the solver call, the peak memory where it was measured (a study's
                      run in its own process), which command made it, the code version
        spec.json, worker.log    a study's run in its own process: its spec and its output

The folders above the key are for reading; the key alone names a run: the first 20 hex digits of
the SHA-256 of

- ``scene``: ``scenes.scene_hash`` of the canonical scene (:func:`canonical`): the resolved
  scene (preset, ``--set`` overrides and dx applied) without its ``[report]`` table (what is
  done with a run does not change the run), for VOF with ``numerics.dx`` replaced by the cell
  size, without the effects the VOF case does not model (``foam_cases.effects.not_modelled``:
  the SPH numerics) and without the preset's name: VOF reads none of them, so a change of the
  SPH dx, of the SPH's density, wall or viscosity terms, or a preset that changes only those
  (``wall_loads`` against ``modern``) does not rerun VOF;
- ``solver`` (``sph`` or ``foam``) and ``resolution`` (the SPH dx or the VOF cell size [m]);
- ``code``: the digest of the solver's sources (``scenes.provenance.solver_digest``: ``sph/`` or
  ``foam_cases/``, and ``scenes/``, by content), so a run made by other solver code is not
  reused, while a commit to the docs, the comparison, the studies or the other solver reuses it.

The number of VOF MPI processes is not in the key: it decomposes the same case. An entry is
written atomically (``scenes.provenance.atomic_folder``), so it is complete or absent. Its run is
reused when ``run/meta.json`` exists; an SPH run that a guard stopped (``status = "unstable"``) is
reused too (the comparison compares it up to its last output). A VOF run that failed in a study
leaves an entry with ``status = "failed"`` and no ``run/meta.json``: the study reads it as a
failure, ``sphvof compare`` runs it again.

The comparison's defaults (dx, cell, field interval and times) are the scene's
``[report.compare]`` table (:func:`compare_scene`, :func:`default_cell`, :func:`default_times`).
"""
from __future__ import annotations

import dataclasses
import datetime
import hashlib
import json
import time
from pathlib import Path

from scenes import scene_hash

CACHE = Path("runs") / "cache"
RUN = "run"
RECORD = "record.json"


# ----------------------------------------------------------------------------------------------
# the comparison's scene and defaults
# ----------------------------------------------------------------------------------------------
def compare_scene(name_or_path: str, preset: str | None = None, overrides=(), dx: float | None = None,
                  interval: float | None = None, force: bool = False):
    """The scene both solvers run: the scene with the comparison's dx and field-output interval
    (the options, else the scene's ``[report.compare]``, else its own)."""
    from scenes import load_scene
    base = load_scene(name_or_path, preset=preset, overrides=list(overrides), force=force)
    d = base.report.compare
    user_keys = {o.split("=", 1)[0].strip() for o in overrides}
    extra = []
    if dx is not None or ("numerics.dx" not in user_keys and d.dx > 0):
        extra.append(f"numerics.dx={dx if dx is not None else d.dx}")
    if interval is not None or ("outputs.interval" not in user_keys and not base.outputs.times):
        iv = interval if interval is not None else (d.interval or base.numerics.end_time / 100)
        extra.append(f"outputs.interval={iv}")
    if not extra:
        return base
    return load_scene(name_or_path, preset=preset, overrides=list(overrides) + extra, force=force)


def default_cell(scene) -> float:
    import foam_cases
    return scene.report.compare.cell or foam_cases.default_cell(scene)


def default_times(scene) -> tuple[float, ...]:
    """The overlay and free-surface-agreement times: the scene's chosen ones, else 4 evenly."""
    chosen = scene.report.compare.times
    if chosen:
        return tuple(t for t in chosen if t <= scene.numerics.end_time + 1e-9)
    end = scene.numerics.end_time
    return tuple(round(end * k / 4, 6) for k in (1, 2, 3, 4))


def scene_tag(scene) -> str:
    return scene.name + (f"_{scene.preset}" if scene.preset and scene.preset != "modern" else "")


def report_dir(scene) -> Path:
    """The comparison report's default folder: ``runs/<scene>[_<preset>]/compare/report``."""
    return Path("runs") / scene_tag(scene) / "compare" / "report"


# ----------------------------------------------------------------------------------------------
# keys and entries
# ----------------------------------------------------------------------------------------------
def canonical(scene, solver: str, resolution: float):
    """The scene as far as the run depends on it (module docstring)."""
    from scenes.model import Report
    numerics, effects = scene.numerics, scene.effects
    preset = scene.preset
    if solver == "foam":
        from foam_cases.effects import not_modelled
        numerics = dataclasses.replace(numerics, dx=float(resolution))
        effects = dataclasses.replace(effects, **{name: None for name in not_modelled(scene)})
        preset = None      # a preset's name is a label; what it changes that VOF reads is hashed
    return dataclasses.replace(scene, numerics=numerics, effects=effects, report=Report(), preset=preset)


def key(scene, solver: str, resolution: float) -> str:
    from scenes.provenance import solver_digest
    blob = json.dumps({"scene": scene_hash(canonical(scene, solver, resolution)), "solver": solver,
                       "resolution": float(resolution), "code": solver_digest(solver)}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def entry(root: Path, scene, solver: str, resolution: float) -> Path:
    """The cache folder of a run (it may not exist yet)."""
    tag = scene.name if solver == "foam" else scene_tag(scene)
    return Path(root) / tag / solver / key(scene, solver, resolution)


def complete(folder: Path) -> bool:
    """An entry whose run can be read (module docstring)."""
    return (Path(folder) / RUN / "meta.json").is_file()


def record(scene, solver: str, resolution: float, status: str, run_wall_s: float, made_by: str,
           **extra) -> dict:
    """What ``record.json`` holds: the run's inputs, its status and the wall time of the solver
    call [s] (``peak_rss_mb``: None unless the run had its own process), who made it, when and
    with which code."""
    from scenes import code_version
    return {"solver": solver, "resolution": float(resolution), "scene": scene.name, "preset": scene.preset,
            "scene_hash": scene_hash(canonical(scene, solver, resolution)), "status": status,
            "run_wall_s": run_wall_s, "peak_rss_mb": None, "made_by": made_by,
            "code_version": code_version(),
            "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            **extra}


def write_record(folder: Path, rec: dict) -> None:
    from scenes.provenance import write_json
    write_json(Path(folder) / RECORD, rec)


def read_record(folder: Path) -> dict | None:
    f = Path(folder) / RECORD
    return json.loads(f.read_text()) if f.is_file() else None


# ----------------------------------------------------------------------------------------------
# running what is missing
# ----------------------------------------------------------------------------------------------
def sph_path(scene, root: Path = CACHE) -> Path:
    return entry(root, scene, "sph", scene.numerics.dx) / RUN


def foam_path(scene, cell: float, root: Path = CACHE) -> Path:
    return entry(root, scene, "foam", cell) / RUN


def ensure_sph(scene, root: Path = CACHE, say=print, force: bool = False, made_by: str = "sphvof compare",
               raise_unstable: bool = False) -> tuple[Path, bool]:
    """(the SPH run folder of ``scene``, ran now?). A run a guard stops is kept in the cache;
    ``raise_unstable``: its SimulationUnstable is raised after it is stored, else it is said."""
    from scenes.provenance import atomic_folder
    from sph.output import run_sph
    from sph.solver import SimulationUnstable
    dx = scene.numerics.dx
    folder = entry(root, scene, "sph", dx)
    if complete(folder):
        return folder / RUN, False
    say(f"running SPH {scene.name} (dx = {dx:g} m) -> {folder / RUN}")
    t0 = time.perf_counter()
    stopped = None
    with atomic_folder(folder, force, kind="run cache entry") as tmp:
        status = "ok"
        try:
            meta = run_sph(scene, tmp / RUN, quiet=True, force=force)
            for w in meta["warnings"]:
                say(f"SPH warning: {w}")
        except SimulationUnstable as err:
            status, stopped = "unstable", err
        write_record(tmp, record(scene, "sph", dx, status, time.perf_counter() - t0, made_by))
    if stopped is not None:
        if raise_unstable:
            raise stopped
        say(f"SPH stopped by a guard ({stopped}); comparing up to its last output")
    say(f"SPH done in {time.perf_counter() - t0:.1f} s")
    return folder / RUN, True


def ensure_foam(scene, cell: float, root: Path = CACHE, np: int = 1, say=print, force: bool = False,
                made_by: str = "sphvof compare") -> tuple[Path, bool]:
    """(the interFoam case of ``scene`` at ``cell``, ran now?); an OpenFOAM failure is raised
    (foam_cases.FoamError) and leaves no entry."""
    import foam_cases
    from scenes.provenance import atomic_folder
    folder = entry(root, scene, "foam", cell)
    if complete(folder):
        return folder / RUN, False
    say(f"running interFoam {scene.name} (cell = {cell:g} m, np = {np}) -> {folder / RUN}")
    t0 = time.perf_counter()
    with atomic_folder(folder, force, kind="run cache entry") as tmp:
        foam_cases.run_scene(scene, tmp / RUN, cell=cell, np=np, quiet=True, force=force)
        write_record(tmp, record(scene, "foam", cell, "ok", time.perf_counter() - t0, made_by, np=np))
    say(f"interFoam done in {time.perf_counter() - t0:.1f} s")
    return folder / RUN, True
