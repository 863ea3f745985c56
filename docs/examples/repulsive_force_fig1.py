"""The paper's Fig. 1: the repulsive wall force PB(r) of Eq. 6 for n1 = 2, 4, ..., 12 (n2 = n1/2
for the paper's recalibrated pair 4/2 and Liu's 12/4 is shown too), D = 1, r0 = 0.5, computed
with the very pair function the solver uses (`sph.effects.walls.liu_repulsion`).

    .venv/bin/python docs/examples/repulsive_force_fig1.py [out.png]
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from sph.effects.base import FLUID, WALL
from sph.effects.walls import liu_repulsion


def force(r: np.ndarray, D: float, r0: float, n1: float, n2: float) -> np.ndarray:
    prm = np.zeros(32)
    off = 20
    prm[off:off + 4] = D, r0, n1, n2
    kind = np.array([FLUID, WALL], np.int32)
    z = np.zeros(2)
    return np.array([liu_repulsion(0, 1, v, 0.0, v * v, 0.0, 0.0, z, z, z, z, z, z, z, kind, prm, off)[0] * v
                     for v in r])  # |a| r = D[(r0/r)^n1 - (r0/r)^n2] / r * r


def main(path="repulsive_force_fig1.png"):
    r = np.linspace(0.3, 0.6, 301)
    fig, ax = plt.subplots(figsize=(6, 4))
    for n1 in (2, 4, 6, 8, 10, 12):
        n2 = {4: 2, 12: 4}.get(n1, n1 / 2)
        ax.plot(r, force(r, 1.0, 0.5, n1, n2), label=f"n1 = {n1}, n2 = {n2:g}")
    ax.set(xlabel="r", ylabel="PB r = D[(r0/r)^n1 - (r0/r)^n2]", title="Eq. 6, D = 1, r0 = 0.5 (paper Fig. 1)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(path)


if __name__ == "__main__":
    main(*sys.argv[1:])
