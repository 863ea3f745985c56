"""The paper's Table 3: replenishment efficiency lambda = Q_baffle / Q_gate (Eq. 7) for the seven
baffle-hole layouts, each a 20 s run of `sluice_gate`, beside the paper's values.

    .venv/bin/python docs/examples/sluice_table3.py [--solver sph|foam] [--dx 0.5] [--np 1]
                                                    [--runs runs/sluice_table3]

dx (SPH particle spacing, or VOF cell size) defaults to the paper's 0.5 m: seven SPH runs of ~4k
particles, about a minute each on 2 cores, or seven interFoam runs of ~12k cells. Finished runs are
reused. Writes table3.csv, table3.md and table3.png (SPH) or table3_foam.* (VOF) under --runs.
"""
from __future__ import annotations

import argparse
import csv
from pathlib import Path

from compare import sluice
from scenes import load_scene
from sph.output import run_sph

LAYOUTS = ["bottom", "middle", "surface", "bottom+middle", "bottom+surface", "middle+surface", "all"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solver", choices=("sph", "foam"), default="sph")
    ap.add_argument("--dx", type=float, default=0.5, help="SPH particle spacing or VOF cell size [m]")
    ap.add_argument("--np", type=int, default=1, help="MPI processes for interFoam")
    ap.add_argument("--end", type=float, default=20.0)
    ap.add_argument("--runs", default="runs/sluice_table3")
    args = ap.parse_args()
    root = Path(args.runs)
    rows = []
    for layout in LAYOUTS:
        prefix = "" if args.solver == "sph" else "foam_"
        out = root / f"{prefix}dx{args.dx:g}_{layout.replace('+', '_')}"
        scene = load_scene("sluice_gate", overrides=[f"geometry.baffles.0.layout={layout}",
                                                     f"numerics.dx={args.dx}", f"numerics.end_time={args.end}"])
        if not (out / "meta.json").exists():
            print(f"running {args.solver} {layout} -> {out}", flush=True)
            if args.solver == "sph":
                meta = run_sph(scene, out, quiet=True)
            else:
                import foam_cases
                meta = foam_cases.run_scene(scene, out, cell=args.dx, np=args.np, quiet=True)
            wall = meta.get("wall_seconds", meta.get("wall_time_s", float("nan")))
            print(f"  {meta['steps']} steps, {wall:.0f} s", flush=True)
        rep = sluice.replenishment(sluice.read_sections(out))
        paper = sluice.PAPER_TABLE3[layout]
        rows.append({"layout": layout, "inflow_m2": rep["inflow_m2"], "gate_outflow_m2": rep["gate_outflow_m2"],
                     "lambda_percent": rep["lambda_percent"], "paper_inflow": paper[0],
                     "paper_gate_outflow": paper[1], "paper_lambda_percent": paper[2]})
    root.mkdir(parents=True, exist_ok=True)
    name = "table3" if args.solver == "sph" else "table3_foam"
    label = f"SPH, dx = {args.dx:g} m" if args.solver == "sph" else f"VOF, cells {args.dx:g} m"
    with open(root / f"{name}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    lines = [f"| holes | through baffle [m^2] | through gate [m^2] | lambda [%] | paper lambda [%] |",
             "|---|---|---|---|---|"]
    lines += [f"| {r['layout']} | {r['inflow_m2']:.1f} | {r['gate_outflow_m2']:.1f} | {r['lambda_percent']:.2f} | "
              f"{r['paper_lambda_percent']:.2f} |" for r in rows]
    (root / f"{name}.md").write_text(f"{label}, t = 0-{args.end:g} s\n\n" + "\n".join(lines) + "\n")
    print("\n".join(lines))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 3.5))
    k = range(len(rows))
    ax.bar([i - 0.2 for i in k], [r["lambda_percent"] for r in rows], 0.4, label=f"sphvof {label}")
    ax.bar([i + 0.2 for i in k], [r["paper_lambda_percent"] for r in rows], 0.4, label="paper (Table 3)")
    ax.set_xticks(list(k), [r["layout"] for r in rows], rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("lambda [%]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(root / f"{name}.png", dpi=110)


if __name__ == "__main__":
    main()
