"""Run what is missing, reuse what is on disk.

The comparison's runs live under ``ROOT/<scene>[_<preset>]/compare/{sph,foam}/<key>``:

- SPH key: ``scenes.scene_hash`` of the resolved scene (its dx and output interval included),
  then the digest of the SPH solver's sources (``scenes.provenance.solver_digest``: ``sph/`` and
  ``scenes/`` by content), so a run made by other solver code is not reused, while a commit that
  changes only the docs, the report or the other solver reuses it;
- VOF key: the hash of the scene with ``numerics.dx`` replaced by the cell size (VOF does not use
  dx), then ``_cell<cell>`` and the digest of ``foam_cases/`` and ``scenes/``: changing the SPH
  dx or the SPH code does not rerun VOF.

A folder with ``meta.json`` is complete (both solvers write atomically) and is reused as it is;
an SPH run stopped by a guard (``status = "unstable"``) is reused too, and compared up to its
last output. Defaults per built-in scene (the compare main job fits about 5 minutes on 2 cores):
"""
from __future__ import annotations

import dataclasses
import shutil
import time
from pathlib import Path

from scenes import scene_hash

# compare-time resolution and field-output interval per scene name; other scenes use the scene's
# own dx, foam_cases.default_cell and an interval of end_time / 100
DEFAULTS = {
    "dam_break": {"dx": 0.004, "cell": 0.005, "interval": 0.01, "times": (0.2, 0.4, 0.8)},
    # the sluice at its scene defaults (dx = cell = 0.25 m, its own output times): the paper's
    # field times for the overlays
    "sluice_gate": {"times": (0.5, 4.0, 7.5, 12.5, 20.0)},
}


def compare_scene(name_or_path: str, preset: str | None = None, overrides=(), dx: float | None = None,
                  interval: float | None = None, force: bool = False):
    """The scene both solvers run: the scene with the compare dx and field-output interval."""
    from scenes import load_scene
    base = load_scene(name_or_path, preset=preset, overrides=list(overrides), force=force)
    d = DEFAULTS.get(base.name, {})
    user_keys = {o.split("=", 1)[0].strip() for o in overrides}
    extra = []
    if dx is not None or ("numerics.dx" not in user_keys and "dx" in d):
        extra.append(f"numerics.dx={dx if dx is not None else d['dx']}")
    if interval is not None or ("outputs.interval" not in user_keys and not base.outputs.times):
        iv = interval if interval is not None else d.get("interval", base.numerics.end_time / 100)
        extra.append(f"outputs.interval={iv}")
    if not extra:
        return base
    return load_scene(name_or_path, preset=preset, overrides=list(overrides) + extra, force=force)


def default_cell(scene) -> float:
    import foam_cases
    return DEFAULTS.get(scene.name, {}).get("cell") or foam_cases.default_cell(scene)


def default_times(scene) -> tuple[float, ...]:
    """The overlay and free-surface-agreement times: the scene's chosen ones, else 4 evenly."""
    d = DEFAULTS.get(scene.name, {})
    if "times" in d:
        return tuple(t for t in d["times"] if t <= scene.numerics.end_time + 1e-9)
    end = scene.numerics.end_time
    return tuple(round(end * k / 4, 6) for k in (1, 2, 3, 4))


def scene_dir(scene, root: Path) -> Path:
    tag = scene.name + (f"_{scene.preset}" if scene.preset and scene.preset != "modern" else "")
    return Path(root) / tag / "compare"


def _code_tag(solver: str) -> str:
    """The solver's source digest in a folder name: a run made by other solver code is not reused."""
    from scenes.provenance import solver_digest
    return solver_digest(solver)


def sph_path(scene, root: Path) -> Path:
    return scene_dir(scene, root) / "sph" / f"{scene_hash(scene)}_{_code_tag('sph')}"


def foam_path(scene, cell: float, root: Path) -> Path:
    canon = dataclasses.replace(scene, numerics=dataclasses.replace(scene.numerics, dx=cell))
    return scene_dir(scene, root) / "foam" / f"{scene_hash(canon)}_cell{cell:g}_{_code_tag('foam')}"


def ensure_sph(scene, root: Path, say=print, force: bool = False) -> tuple[Path, bool]:
    """(run folder, ran now?)."""
    from sph.output import run_sph
    from sph.solver import SimulationUnstable
    out = sph_path(scene, root)
    if (out / "meta.json").exists():
        return out, False
    say(f"running SPH {scene.name} (dx = {scene.numerics.dx:g} m) -> {out}")
    t0 = time.perf_counter()
    try:
        meta = run_sph(scene, out, quiet=True, force=force)
        for w in meta["warnings"]:
            say(f"SPH warning: {w}")
    except SimulationUnstable as err:
        say(f"SPH stopped by a guard ({err}); comparing up to its last output")
    say(f"SPH done in {time.perf_counter() - t0:.1f} s")
    return out, True


def ensure_foam(scene, cell: float, root: Path, np: int = 1, say=print, force: bool = False) -> tuple[Path, bool]:
    import foam_cases
    out = foam_path(scene, cell, root)
    if (out / "meta.json").exists():
        return out, False
    if out.exists():            # written but not run to the end: start again
        shutil.rmtree(out)
    say(f"running interFoam {scene.name} (cell = {cell:g} m, np = {np}) -> {out}")
    t0 = time.perf_counter()
    foam_cases.run_scene(scene, out, cell=cell, np=np, quiet=True, force=force)
    say(f"interFoam done in {time.perf_counter() - t0:.1f} s")
    return out, True
