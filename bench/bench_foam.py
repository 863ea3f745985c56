"""Dam break in VOF at several cell sizes: cells, steps, wall time, Martin & Moyce deviations,
volume drift. Serial by default (the numbers in docs/foam.md come from this script).

    .venv/bin/python bench/bench_foam.py --cell 0.005 --cell 0.0025 --out runs/bench_foam

Each run's case (with meta.json; compare.dam_break.foam_report writes comparison/front.csv,
height.csv, martin_moyce.png) stays in
OUT/dam_break_<cell>; a summary table is printed and written to OUT/summary.json.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

# this checkout's packages, not an editable install of another one (`python bench/...` puts only
# bench/ on sys.path)
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scenes import load_scene  # noqa: E402
from scenes.provenance import write_json  # noqa: E402

import foam_cases as fc  # noqa: E402
from compare.dam_break import foam_report  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cell", type=float, action="append", help="cell size [m] (repeatable)")
    ap.add_argument("--end-time", type=float, default=1.0)
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("runs/bench_foam"))
    args = ap.parse_args(argv)
    cells = args.cell or [0.005]
    scene = load_scene("dam_break", overrides=[f"numerics.end_time={args.end_time}"])
    rows = []
    for cell in cells:
        case = args.out / f"dam_break_{cell * 1000:g}mm"
        fc.write_case(scene, case, cell=cell)
        meta = fc.run_case(case, np=args.np)
        mm = foam_report(case, scene)
        row = {"cell_m": cell, "cells": meta["cells"], "steps": meta["steps"],
               "wall_time_s": meta["wall_time_s"], "np": args.np,
               "volume_drift": meta["water_volume"]["drift"],
               "volume_max_abs_drift": meta["water_volume"]["max_abs_drift"],
               "volume_balance_drift": meta["water_volume"]["balance_drift"],
               "left_through_top_m3": meta["water_volume"]["left_through_open_patches"],
               "front_deviation": mm.get("front_deviation"),
               "height_deviation": mm.get("height_deviation"),
               "height_max_abs_deviation_tau_le_3": mm.get("height_max_abs_deviation_tau_le_3"),
               "case": str(case)}
        rows.append(row)
        print(json.dumps(row, indent=1), flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / "summary.json", rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
