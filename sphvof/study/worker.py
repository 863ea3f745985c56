"""One study run: ``python -m sphvof.study.worker SPEC.json FOLDER`` (a fresh process, so that its
peak memory is its own), or :func:`run_spec` in the calling process.

Writes ``FOLDER/run`` (the solver's normal output folder: SPH ``run_sph``, VOF ``run_scene``) and
``FOLDER/result.json``: status (``ok``, ``unstable`` = stopped by an SPH guard with its diagnosis,
``failed`` = interFoam failed, with its message), counts, steps and times. A run that stops is a
result, not an error: the stability suite needs to see it.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path


def run_spec(spec, folder: Path) -> dict:
    folder = Path(folder)
    scene = spec.resolved()
    t0 = time.perf_counter()
    if spec.solver == "sph":
        res = _sph(scene, folder / "run")
    elif spec.solver == "foam":
        res = _foam(scene, spec.resolution, folder / "run")
    else:
        raise ValueError(f"solver {spec.solver!r}: allowed: sph, foam")
    res["run_wall_s"] = time.perf_counter() - t0
    res["solver"] = spec.solver
    res["resolution"] = spec.resolution
    return res


def _sph(scene, out: Path) -> dict:
    from sph.numerics import derive
    from sph.output import run_sph
    from sph.solver import SimulationUnstable
    diagnosis = None
    try:
        run_sph(scene, out, quiet=True, force=True)   # the study's cases are deliberate
        status = "ok"
    except SimulationUnstable as err:
        status, diagnosis = "unstable", err.diagnosis
    meta = json.loads((out / "meta.json").read_text())
    num = meta["numerics"]
    return {
        "status": status, "diagnosis": diagnosis, "warnings": list(num.get("warnings") or derive(scene, force=True).warnings),
        "size": meta["particles"]["total"], "size_unit": "particles", "fluid": meta["particles"]["fluid"],
        "steps": meta["steps"], "t_end": meta["t_end"], "end_time": scene.numerics.end_time,
        "solver_s": meta["solver_seconds"], "compile_s": meta["compile_seconds"],
        "wall_s": meta["wall_seconds"], "mass_initial": meta["mass_initial"], "mass_final": meta["mass_final"],
        "max_density_deviation": meta["max_density_deviation"], "c0": num["c0"], "dt_min": meta["dt_min"],
        "dt_max": meta["dt_max"], "dt_limits": num["dt_limits"], "h": num["h"],
        "particle_mass": num["particle_mass"],
    }


def _foam(scene, cell: float, out: Path) -> dict:
    import foam_cases
    from foam_cases import FoamError
    try:
        meta = foam_cases.run_scene(scene, out, cell=cell, np=1, quiet=True)
    except FoamError as err:
        return {"status": "failed", "diagnosis": {"message": str(err)[:4000]}, "warnings": [],
                "size": None, "size_unit": "cells", "steps": None, "end_time": scene.numerics.end_time}
    wv = meta.get("water_volume") or {}
    return {
        "status": "ok", "diagnosis": None, "warnings": [], "size": meta.get("cells"), "size_unit": "cells",
        "steps": meta.get("steps"), "t_end": meta.get("end_time"), "end_time": scene.numerics.end_time,
        "solver_s": meta.get("wall_time_s"), "wall_s": meta.get("wall_time_s"), "compile_s": 0.0,
        "volume_max_abs_drift": wv.get("max_abs_drift"), "volume_drift": wv.get("drift"),
        "volume_max_abs_balance_drift": wv.get("max_abs_balance_drift"),
    }


def main(argv: list[str]) -> int:
    from .runs import RunSpec
    spec = RunSpec.from_dict(json.loads(Path(argv[0]).read_text()))
    folder = Path(argv[1])
    res = run_spec(spec, folder)
    from scenes.provenance import write_json
    write_json(folder / "result.json", res)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
