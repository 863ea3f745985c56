"""The paper's Fig. 1: the repulsive wall force PB(r) of Eq. 6 for n1 = 2, 4, ..., 12 (n2 = n1/2;
the paper's recalibrated pair 4/2 and Liu & Liu's 12/4 among them), D = 1, r0 = 0.5, computed
with the very pair function the solver uses (`sph.effects.walls.liu_repulsion`).

    .venv/bin/python docs/examples/repulsive_force_fig1.py [out.png]

The gallery page "The paper's Fig. 1" is made from :func:`plot` and :func:`force`
(`sphvof docs --gallery paper_fig1`).
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from types import SimpleNamespace

from sph.effects import walls
from sph.effects.base import FLUID, WALL

D, R0 = 1.0, 0.5
PAIRS = [(n1, {4: 2, 12: 4}.get(n1, n1 / 2)) for n1 in (2, 4, 6, 8, 10, 12)]


def force(r: np.ndarray, D: float, r0: float, n1: float, n2: float) -> np.ndarray:
    """PB r = D[(r0/r)^n1 - (r0/r)^n2] at the distances ``r``: the solver's pair function (its
    Python body, ``py_func``: the compiled one takes the solver's state) on a fluid particle
    and a wall particle ``r`` apart along x."""
    prm = np.zeros(max(walls.D, walls.R0, walls.N1, walls.N2) + 1)
    prm[[walls.D, walls.R0, walls.N1, walls.N2]] = D, r0, n1, n2
    state = SimpleNamespace(kind=np.array([FLUID, WALL], np.int32))
    pair = walls.liu_repulsion.py_func
    # the acceleration is D[(r0/r)^n1 - (r0/r)^n2] / r^2 times (x, y): times r, PB r
    return np.array([pair(0, 1, v, 0.0, v * v, 0.0, 0.0, state, prm, 0)[0] * v for v in np.atleast_1d(r)])


def plot(path="repulsive_force_fig1.png"):
    r = np.linspace(0.3, 0.6, 301)
    fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    for n1, n2 in PAIRS:
        bold = (n1, n2) in ((4, 2), (12, 4))
        ax.plot(r, force(r, D, R0, n1, n2), lw=2.0 if bold else 1.0,
                label=f"n1 = {n1}, n2 = {n2:g}" + {4: " (the paper)", 12: " (Liu & Liu)"}.get(n1, ""))
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set(xlabel="r", ylabel=r"$P_B\,r = D[(r_0/r)^{n_1} - (r_0/r)^{n_2}]$",
           title=f"Eq. 6, D = {D:g}, r0 = {R0:g} (paper Fig. 1)", ylim=(-0.5, 10))
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == "__main__":
    print(plot(*sys.argv[1:]))
