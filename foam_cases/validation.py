"""Dam break in VOF against Martin & Moyce (1952): CSV, PNG and deviations in the run output.

Uses the reference loader and the dimensionless conversions of ``compare.experiments``
(front Z = z/L vs T = t sqrt(2g/L); height H = eta/(2L) vs tau = t sqrt(g/L); L =
``scene.reference.length``). This reaches one floor up, into compare, for data only; the
comparison module proper can take this over and call it for both solvers.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

FRONT_T = (1.0, 2.0, 3.0)


def dam_break_report(case: Path, scene, out: Path) -> dict:
    """Write front.csv, height.csv and martin_moyce.png to ``out``; return the deviations."""
    from compare.experiments import (MartinMoyce, front_to_dimensionless,
                                     height_to_dimensionless, relative_deviation)
    from .reader import front_and_height
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    L = scene.reference.length
    g = math.hypot(*scene.fluid.g)
    res = front_and_height(case, scene)
    t, front, height = res["t"], res["front"], res["height"]
    ok = np.isfinite(front)
    T, Z = front_to_dimensionless(t[ok], front[ok], L, g)
    tau, H = height_to_dimensionless(t, height, L, g)
    try:
        mm = MartinMoyce.load()
    except FileNotFoundError as err:
        return {"error": str(err)}
    with open(out / "front.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "front_m", "T", "Z"])
        w.writerows(zip(t[ok], front[ok], T, Z))
    with open(out / "height.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "height_m", "tau", "H"])
        w.writerows(zip(t, height, tau, H))

    at_T = [x for x in FRONT_T if len(T) and T.max() >= x]
    dev_front = relative_deviation(T, Z, mm.T_front, mm.Z_front, at_T) if at_T else np.array([])
    at_tau = mm.tau_height[(mm.tau_height <= min(3.0, tau.max())) & (mm.tau_height > 0)]
    dev_h = relative_deviation(tau, H, mm.tau_height, mm.H_height, at_tau) if len(at_tau) else np.array([])
    result = {
        "L": L,
        "front_deviation": {f"T={x:g}": float(d) for x, d in zip(at_T, dev_front)},
        "height_deviation": {f"tau={x:g}": float(d) for x, d in zip(at_tau, dev_h)},
        "height_max_abs_deviation_tau_le_3": float(np.max(np.abs(dev_h))) if len(dev_h) else None,
        "files": ["front.csv", "height.csv", "martin_moyce.png"],
        "source": mm.source,
    }
    _plot(out / "martin_moyce.png", T, Z, tau, H, mm, scene)
    return result


def _plot(path: Path, T, Z, tau, H, mm, scene) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(T, Z, "-", label="interFoam (VOF)")
    a.plot(mm.T_front, mm.Z_front, "o", mfc="none", label="Martin & Moyce (1952)")
    a.set_xlabel(r"$T = t\sqrt{2g/L}$")
    a.set_ylabel(r"$Z = z/L$")
    a.set_title("surge front")
    a.set_xlim(0, 4.0)   # the surge reaches the far wall (Z = 4 in this tank) near T = 3.2
    a.legend()
    b.plot(tau, H, "-", label="interFoam (VOF)")
    b.plot(mm.tau_height, mm.H_height, "o", mfc="none", label="Martin & Moyce (1952)")
    b.set_xlabel(r"$\tau = t\sqrt{g/L}$")
    b.set_ylabel(r"$H = \eta/(2L)$")
    b.set_title("residual column height")
    b.legend()
    fig.suptitle(f"{scene.name}: VOF vs Martin & Moyce, L = {scene.reference.length} m")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
