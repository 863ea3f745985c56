"""Observed order of convergence and Roache's grid-convergence index (GCI).

For a scalar f computed on three resolutions h1 < h2 < h3 with a constant refinement ratio
r = h2/h1 = h3/h2 (2 in the studies: dx and the cell size are halved), with
eps21 = f2 - f1 and eps32 = f3 - f2 (Roache 1998, "Verification and Validation in Computational
Science and Engineering"; Celik et al. 2008, J. Fluids Eng. 130:078001, doi:10.1115/1.2960953):

- observed order        p = ln|eps32 / eps21| / ln r
- convergence kind      monotone if eps32/eps21 > 0, oscillatory if < 0 (p then from |.|)
- Richardson estimate   f_ext = (r^p f1 - f2) / (r^p - 1)
- relative change       e21 = |(f1 - f2) / f1|
- fine-grid GCI         GCI21 = Fs e21 / (r^p - 1), safety factor Fs = 1.25 (three grids)

GCI21 is an error band on f1: the converged value lies within f1 (1 +- GCI21) with roughly 95 %
confidence when the three levels are in the asymptotic range; ``asymptotic`` reports
GCI32 / (r^p GCI21), which is ~1 there. p is not computed when eps21 = 0 or eps32 = 0; with
p <= 0 (|eps21| >= |eps32|: the change does not shrink) the kind ends in 'diverging' and no
f_ext or GCI is given.
"""
from __future__ import annotations

import math

import numpy as np

FS = 1.25


def observed_order(f1: float, f2: float, f3: float, r: float = 2.0) -> dict:
    """p, f_ext, GCI21, GCI32 and the kind of convergence of fine/medium/coarse values."""
    out = {"f1": f1, "f2": f2, "f3": f3, "r": r, "p": math.nan, "kind": "undetermined",
           "f_ext": math.nan, "gci_fine": math.nan, "gci_coarse": math.nan, "asymptotic": math.nan}
    if not all(map(math.isfinite, (f1, f2, f3))):
        return out
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0 or e32 == 0:
        out["kind"] = "no change"
        return out
    ratio = e32 / e21
    p = math.log(abs(ratio)) / math.log(r)
    rp = r ** p
    out.update(p=p, kind="monotone" if ratio > 0 else "oscillatory")
    if p <= 0 or abs(rp - 1) < 1e-12:
        # the change grows with refinement: not in the asymptotic range, no error band
        out["kind"] += " diverging" if p < 0 else ""
        return out
    out["f_ext"] = (rp * f1 - f2) / (rp - 1)
    if f1 != 0:
        out["gci_fine"] = FS * abs(e21 / f1) / (rp - 1)
    if f2 != 0:
        out["gci_coarse"] = FS * abs(e32 / f2) / (rp - 1)
    if out["gci_fine"] > 0:
        out["asymptotic"] = out["gci_coarse"] / (rp * out["gci_fine"])
    return out


def slope_order(h, err) -> float:
    """Least-squares slope of log(err) against log(h): the order of a monotone error decay
    (NaN with fewer than two positive finite errors)."""
    h, err = np.asarray(h, float), np.asarray(err, float)
    ok = np.isfinite(err) & (err > 0) & np.isfinite(h) & (h > 0)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(h[ok]), np.log(err[ok]), 1)[0])
