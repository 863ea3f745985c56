"""The paper's Table 3: replenishment efficiency lambda = Q_baffle / Q_gate (Eq. 7) for the seven
baffle-hole layouts, each a 20 s run of `sluice_gate`, beside the paper's values.

    .venv/bin/python docs/examples/sluice_table3.py [--solver sph|foam] [--dx 0.5] [--np 1]
                                                    [--cache runs/cache] [--out runs/sluice_table3]

dx (SPH particle spacing, or VOF cell size) defaults to the paper's 0.5 m: seven SPH runs of ~4k
particles, about a minute each on 2 cores, or seven interFoam runs of ~12k cells. The runs live in
the run cache that `sphvof compare`, the studies and the gallery share (compare.runs), so a
finished run is reused. Writes table3.csv, table3.md and table3.png (SPH) or table3_foam.* (VOF)
under --out. The gallery page "The paper's Table 3" is made from :func:`table` and :func:`plot`
(`sphvof docs --gallery paper_table3`).
"""
from __future__ import annotations

import argparse
import csv
from pathlib import Path

from compare import runs, sluice
from scenes import load_scene

SCENE = "sluice_gate"
LAYOUTS = ["bottom", "middle", "surface", "bottom+middle", "bottom+surface", "middle+surface", "all"]


def table(solver: str, overrides=(), root: Path = runs.CACHE, np: int = 1, say=print,
          made_by: str = "docs/examples/sluice_table3.py") -> tuple[list[dict], list[Path]]:
    """(one row per layout, the run folders): the `sluice_gate` scene with ``overrides`` (its
    resolution: numerics.dx for SPH, numerics.vof_cell for VOF) and each baffle layout, run
    where the run cache ``root`` does not hold it."""
    rows, folders = [], []
    for layout in LAYOUTS:
        scene = load_scene(SCENE, overrides=[f"geometry.baffles.0.layout={layout}", *overrides])
        if solver == "sph":
            run, _ = runs.ensure_sph(scene, root, say=say, made_by=made_by)
        else:
            run, _ = runs.ensure_foam(scene, runs.default_cell(scene), root, np=np, say=say, made_by=made_by)
        rep = sluice.replenishment(sluice.read_sections(run))
        paper = sluice.PAPER_TABLE3[layout]
        rows.append({"layout": layout, "inflow_m2": rep["inflow_m2"], "gate_outflow_m2": rep["gate_outflow_m2"],
                     "lambda_percent": rep["lambda_percent"], "paper_inflow": paper[0],
                     "paper_gate_outflow": paper[1], "paper_lambda_percent": paper[2]})
        folders.append(run)
    return rows, folders


def plot(tables: dict[str, list[dict]], path: Path) -> Path:
    """lambda per layout: one bar per table ``{label: rows}`` and the paper's."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
    labels = list(tables) + ["paper (Table 3)"]
    first = next(iter(tables.values()))
    width = 0.8 / len(labels)
    for j, label in enumerate(labels):
        vals = ([r["paper_lambda_percent"] for r in first] if j == len(labels) - 1
                else [r["lambda_percent"] for r in tables[label]])
        ax.bar([i + (j - (len(labels) - 1) / 2) * width for i in range(len(first))], vals, width,
               label=label, color="0.6" if j == len(labels) - 1 else None)
    ax.set_xticks(range(len(first)), [r["layout"] for r in first], rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("lambda = Q_baffle / Q_gate [%]")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solver", choices=("sph", "foam"), default="sph")
    ap.add_argument("--dx", type=float, default=0.5, help="SPH particle spacing or VOF cell size [m]")
    ap.add_argument("--np", type=int, default=1, help="MPI processes for interFoam")
    ap.add_argument("--end", type=float, default=20.0)
    ap.add_argument("--cache", default=str(runs.CACHE), help="the run cache (default runs/cache)")
    ap.add_argument("--out", default="runs/sluice_table3")
    args = ap.parse_args()
    overrides = [f"numerics.dx={args.dx}", f"numerics.vof_cell={args.dx}", f"numerics.end_time={args.end}"]
    rows, _ = table(args.solver, overrides, Path(args.cache), np=args.np)
    root = Path(args.out)
    root.mkdir(parents=True, exist_ok=True)
    name = "table3" if args.solver == "sph" else "table3_foam"
    label = f"SPH, dx = {args.dx:g} m" if args.solver == "sph" else f"VOF, cells {args.dx:g} m"
    with open(root / f"{name}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    lines = ["| holes | through baffle [m^2] | through gate [m^2] | lambda [%] | paper lambda [%] |",
             "|---|---|---|---|---|"]
    lines += [f"| {r['layout']} | {r['inflow_m2']:.1f} | {r['gate_outflow_m2']:.1f} | {r['lambda_percent']:.2f} | "
              f"{r['paper_lambda_percent']:.2f} |" for r in rows]
    (root / f"{name}.md").write_text(f"{label}, t = 0-{args.end:g} s\n\n" + "\n".join(lines) + "\n")
    print("\n".join(lines))
    plot({f"sphvof {label}": rows}, root / f"{name}.png")


if __name__ == "__main__":
    main()
