"""Dam break against Martin & Moyce (1952): one report for any solver's front and height series.

Definitions (the same for SPH and VOF): the surge front z(t) is the largest x of fluid in the
scene's front band (SPH: fluid particles; VOF: cells with alpha.water >= 0.5); the residual
column height eta(t) is the wetted depth of the section named ``column`` (the vertical integral
of the fluid fraction, SPH kernel-interpolated, VOF alpha.water). Deviations are
(simulated - experiment) / experiment, both curves interpolated linearly.

The front is reported twice: raw (the simulated t = 0 is the experiment's t = 0), and with the
simulated front delayed by :data:`FRONT_TIME_SHIFT` in T = t sqrt(2 g / L), i.e. the simulated
series is compared at T_sim + FRONT_TIME_SHIFT. A simulation releases its column at t = 0 in
an instant; the experiment's records have their own time origin, and every solver's front runs
ahead of them early on (docs/compare.md). The ``*_delayed`` keys carry the second number; the
raw keys keep their meaning.

The post-processing of the scenes of kind ``dam_break`` (``[report] kind``, compare.postprocess):
a scene with the reference data set :data:`DATASET`, a front band (its first: the surge) and the
section ``column`` gets these curves and deviations after ``sphvof run`` (SPH), in the comparison
report and as the cost study's error against the experiment.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .experiments import MartinMoyce, front_to_dimensionless, height_to_dimensionless, relative_deviation
from .postprocess import PostProcessing, ReportSection, needs

DATASET = "martin_moyce_1952_n2"    # the reference data set this post-processing reads
FRONT_T = (1.0, 2.0, 3.0)
HEIGHT_TAU_MAX = 3.0

FRONT_TIME_SHIFT = 0.175
"""Delay of the simulated surge front against Martin & Moyce, in T = t sqrt(2 g / L) (L the
column's width): the simulated front at T_sim is compared with the experiment at
T_sim + FRONT_TIME_SHIFT. Source: the Lethe project's dam-break example (chaos-polymtl/lethe,
``examples/multiphysics/dam-break/dam-break-2d.py``: ``time_correction = 0.175``, added to the
simulated ``t * sqrt(2 g / L1)``, L1 = 3.5 the column width, before plotting it against Martin &
Moyce's front values, Table 2 to two decimals). Lethe gives no derivation; the value is an empirical offset for the
experiment's release, not a property of any solver. The raw comparison stays the primary one."""


def deviations(t, front, height, L: float, g: float) -> dict:
    mm = MartinMoyce.load()
    ok = np.isfinite(front)
    T, Z = front_to_dimensionless(np.asarray(t)[ok], np.asarray(front)[ok], L, g)
    tau, H = height_to_dimensionless(np.asarray(t), np.asarray(height), L, g)
    at_T = [x for x in FRONT_T if len(T) and T.max() >= x]
    dev_f = relative_deviation(T, Z, mm.T_front, mm.Z_front, at_T) if at_T else np.array([])
    at_tau = mm.tau_height[(mm.tau_height <= min(HEIGHT_TAU_MAX, tau.max() if len(tau) else 0))]
    dev_h = relative_deviation(tau, H, mm.tau_height, mm.H_height, at_tau) if len(at_tau) else np.array([])
    # the front over the whole tabulated range T in [1, 3] (table points), for the 15 % criterion
    tab = mm.T_front[(mm.T_front >= 1.0) & (mm.T_front <= 3.0) & (mm.T_front <= (T.max() if len(T) else 0))]
    dev_f_tab = relative_deviation(T, Z, mm.T_front, mm.Z_front, tab) if len(tab) else np.array([])
    # the same with the simulated front delayed by FRONT_TIME_SHIFT (its series at T + shift)
    Td = T + FRONT_TIME_SHIFT
    at_Td = [x for x in FRONT_T if len(Td) and Td.min() <= x <= Td.max()]
    dev_fd = relative_deviation(Td, Z, mm.T_front, mm.Z_front, at_Td) if at_Td else np.array([])
    tabd = mm.T_front[(mm.T_front >= 1.0) & (mm.T_front <= 3.0)]
    tabd = tabd[(tabd >= (Td.min() if len(Td) else np.inf)) & (tabd <= (Td.max() if len(Td) else -np.inf))]
    dev_fd_tab = relative_deviation(Td, Z, mm.T_front, mm.Z_front, tabd) if len(tabd) else np.array([])
    return {
        "T": T, "Z": Z, "tau": tau, "H": H, "mm": mm,
        "front_deviation": {f"T={x:g}": float(d) for x, d in zip(at_T, dev_f)},
        "front_max_abs_deviation_T_1_3": float(np.max(np.abs(dev_f_tab))) if len(dev_f_tab) else None,
        "front_time_shift": FRONT_TIME_SHIFT,
        "front_deviation_delayed": {f"T={x:g}": float(d) for x, d in zip(at_Td, dev_fd)},
        "front_max_abs_deviation_T_1_3_delayed": (float(np.max(np.abs(dev_fd_tab))) if len(dev_fd_tab)
                                                  else None),
        "height_deviation": {f"tau={x:g}": float(d) for x, d in zip(at_tau, dev_h)},
        "height_max_abs_deviation_tau_le_3": float(np.max(np.abs(dev_h))) if len(dev_h) else None,
    }


def report(series: dict[str, dict], scene, out: Path) -> dict:
    """Write martin_moyce.csv and martin_moyce.png for one or more solvers' series
    ``{label: {"t", "front", "height"}}``; return each label's deviations."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    L = scene.reference.length
    g = math.hypot(*scene.fluid.g)
    results = {label: deviations(s["t"], s["front"], s["height"], L, g) for label, s in series.items()}
    with open(out / "martin_moyce.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["solver", "t_s", "front_m", "height_m", "T", "Z", "tau", "H", "T_delayed"])
        for label, s in series.items():
            t, f, h = (np.asarray(s[k]) for k in ("t", "front", "height"))
            for k in range(len(t)):
                T = t[k] * math.sqrt(2 * g / L)
                w.writerow([label, f"{t[k]:.6g}", f"{f[k]:.6g}", f"{h[k]:.6g}",
                            f"{T:.5g}", f"{f[k] / L:.5g}",
                            f"{t[k] * math.sqrt(g / L):.5g}", f"{h[k] / (2 * L):.5g}",
                            f"{T + FRONT_TIME_SHIFT:.5g}"])
    _plot(out / "martin_moyce.png", results, scene)
    return {label: {k: v for k, v in r.items() if k not in ("T", "Z", "tau", "H", "mm")}
            for label, r in results.items()} | {"files": ["martin_moyce.csv", "martin_moyce.png"],
                                                "source": MartinMoyce.source}


def _plot(path: Path, results: dict, scene) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    mm = next(iter(results.values()))["mm"]
    for label, r in results.items():
        line, = a.plot(r["T"], r["Z"], "-", label=label)
        a.plot(r["T"] + FRONT_TIME_SHIFT, r["Z"], "--", color=line.get_color(), lw=1,
               label=f"{label}, delayed by T = {FRONT_TIME_SHIFT:g}")
        b.plot(r["tau"], r["H"], "-", label=label)
    a.plot(mm.T_front, mm.Z_front, "ko", mfc="none", label="Martin & Moyce (1952)")
    b.plot(mm.tau_height, mm.H_height, "ko", mfc="none", label="Martin & Moyce (1952)")
    a.set(xlabel=r"$T = t\sqrt{2g/L}$", ylabel=r"$Z = z/L$", title="surge front", xlim=(0, 4))
    b.set(xlabel=r"$\tau = t\sqrt{g/L}$", ylabel=r"$H = \eta/(2L)$", title="residual column height",
          xlim=(0, 6))
    a.legend(fontsize="small")
    b.legend()
    fig.suptitle(f"{scene.name} ({scene.preset or 'default'}): L = {scene.reference.length} m")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def sph_series(run: Path, front_name: str = "surge") -> dict:
    """Front and column-height series of an SPH run folder (the front band ``front_name``)."""
    run = Path(run)
    fr = _read(run / "fronts.csv")
    se = _read(run / "sections.csv")
    t = np.array([float(r["t"]) for r in fr if r["front"] == front_name])
    front = np.array([float(r["x"]) for r in fr if r["front"] == front_name])
    th = {float(r["t"]): float(r["depth"]) for r in se if r["section"] == "column"}
    height = np.array([th.get(v, np.nan) for v in t])
    return {"t": t, "front": front, "height": height}


def _read(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def foam_series(case: Path, scene=None) -> dict:
    """Front and column-height series of an interFoam case (``foam_cases.front_and_height``:
    the function-object line sets every ``outputs.sample_interval``)."""
    from foam_cases import front_and_height
    res = front_and_height(Path(case), scene)
    return {"t": res["t"], "front": res["front"], "height": res["height"]}


def foam_report(case: Path, scene, out: Path | None = None) -> dict:
    """Martin & Moyce report of one interFoam case, as the VOF runner used to write it (moved
    here from ``foam_cases.validation`` so that foam_cases does not import compare): writes
    front.csv, height.csv, martin_moyce.csv and martin_moyce.png to ``out`` (default
    ``case/comparison``) and returns the VOF deviations plus ``files`` and ``source``."""
    case = Path(case)
    out = Path(out) if out is not None else case / "comparison"
    out.mkdir(parents=True, exist_ok=True)
    s = foam_series(case, scene)
    L, g = scene.reference.length, math.hypot(*scene.fluid.g)
    ok = np.isfinite(s["front"])
    T, Z = front_to_dimensionless(s["t"][ok], s["front"][ok], L, g)
    tau, H = height_to_dimensionless(s["t"], s["height"], L, g)
    with open(out / "front.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "front_m", "T", "Z"])
        w.writerows(zip(s["t"][ok], s["front"][ok], T, Z))
    with open(out / "height.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "height_m", "tau", "H"])
        w.writerows(zip(s["t"], s["height"], tau, H))
    rep = report({"interFoam (VOF)": s}, scene, out)
    res = dict(rep["interFoam (VOF)"])
    res.update(L=L, files=["front.csv", "height.csv"] + rep["files"], source=rep["source"])
    return res


# ----------------------------------------------------------------------------------------------
# the post-processing of kind "dam_break" (compare.postprocess)
# ----------------------------------------------------------------------------------------------
def missing(scene) -> str | None:
    """What a scene of this kind lacks for its post-processing, in one line (None: nothing)."""
    need = []
    if scene.reference is None or scene.reference.dataset != DATASET:
        need.append(f"[reference] dataset = {DATASET!r} with its length L (the column's width)")
    if not scene.outputs.fronts:
        need.append("a front band in outputs.fronts (the surge)")
    if not any(s.name == "column" for s in scene.outputs.sections):
        need.append("a section named 'column' in outputs.sections (the residual column)")
    return needs(need)


def after_run(scene, run: Path, solver: str, say=print) -> dict | None:
    """``sphvof run``: an SPH run gets martin_moyce.csv and .png in its folder and one line of
    deviations (a VOF case gets them from :func:`foam_report`)."""
    if solver != "sph":
        return None
    rep = report({"SPH": sph_series(run, scene.outputs.fronts[0].name)}, scene, run)
    d = rep["SPH"]
    fr = ", ".join(f"{k} {v:+.1%}" for k, v in d["front_deviation"].items()) or "n/a"
    frd = ", ".join(f"{k} {v:+.1%}" for k, v in d["front_deviation_delayed"].items()) or "n/a"
    hmax = d["height_max_abs_deviation_tau_le_3"]       # None: the run ends before tau = 0.56
    say(f"Martin & Moyce: front {fr} (delayed by T = {FRONT_TIME_SHIFT:g}: {frd}); height max |dev| "
        f"(tau <= 3) {'n/a' if hmax is None else f'{hmax:.1%}'} -> {Path(run) / 'martin_moyce.png'}")
    return rep


def compare_section(scene, sph, vof, series_sph: dict, series_vof: dict, reference: dict, figures: Path):
    """The comparison report's Martin & Moyce part: both solvers' front and column height (the
    sampled series of the report) against the tables; None when the data are not found."""
    if not reference:
        return None
    series = {}
    fk = f"{scene.outputs.fronts[0].name}:front"
    for s, label in ((series_sph, "SPH"), (series_vof, "VOF")):
        if fk in s and "column:depth" in s:
            series[label] = {"t": s[fk].t, "front": s[fk].values, "height": s["column:depth"].values}
    if not series:
        return None
    mm = report(series, scene, figures)
    return ReportSection("martin_moyce", mm, ["martin_moyce.png"], tables=report_tables(mm),
                         alt="Martin & Moyce")


def report_tables(mm: dict) -> list[tuple[str, list[str], list[list[str]]]]:
    """The comparison report's table of the deviations."""
    def fmt(v):
        return "-" if v is None or not math.isfinite(v) else f"{v:.3g}"
    def devs(d):
        return ", ".join(f"{k} {v:+.1%}" for k, v in d.items()) or "-"
    rows = []
    for label in ("SPH", "VOF"):
        if label in mm:
            d = mm[label]
            rows.append([label, devs(d["front_deviation"]), fmt(d.get("front_max_abs_deviation_T_1_3")),
                         devs(d.get("front_deviation_delayed", {})),
                         fmt(d.get("front_max_abs_deviation_T_1_3_delayed")),
                         fmt(d.get("height_max_abs_deviation_tau_le_3"))])
    return [("Martin & Moyce (1952): relative deviations",
             ["solver", "front at T", "front max |dev| (T 1-3)", f"front at T, delayed by {FRONT_TIME_SHIFT:g}",
              "delayed: max |dev| (T 1-3)", "height max |dev| (tau <= 3)"], rows)]


def experiment_error(s: dict | None, scene) -> dict:
    """The cost study's error against the experiment of a ``{"t", "front", "height"}`` series:
    e_exp, the RMS of the relative deviations of the front at the tabulated T in [1, 3] and of
    the column height at the tabulated tau <= 3, and the largest deviations of each; the front's
    also with the simulated front delayed by :data:`FRONT_TIME_SHIFT` (e_exp stays raw)."""
    from .experiments import MartinMoyce
    nan = {"e_exp": math.nan, "front_dev_max": math.nan, "front_dev_max_delayed": math.nan,
           "height_dev_max": math.nan}
    if s is None:
        return nan
    L, g = scene.reference.length, math.hypot(*scene.fluid.g)
    mm = MartinMoyce.load()
    ok = np.isfinite(s["front"])
    T, Z = front_to_dimensionless(s["t"][ok], s["front"][ok], L, g)
    okh = np.isfinite(s["height"])
    tau, H = height_to_dimensionless(s["t"][okh], s["height"][okh], L, g)
    devs = []
    if len(T):
        at = mm.T_front[(mm.T_front >= 1) & (mm.T_front <= min(3, T.max()))]
        devs += list(relative_deviation(T, Z, mm.T_front, mm.Z_front, at))
    if len(tau):
        at = mm.tau_height[mm.tau_height <= min(3, tau.max())]
        devs += list(relative_deviation(tau, H, mm.tau_height, mm.H_height, at))
    d = deviations(s["t"], s["front"], s["height"], L, g)
    return {"e_exp": float(np.sqrt(np.mean(np.square(devs)))) if devs else math.nan,
            "front_dev_max": d["front_max_abs_deviation_T_1_3"] or math.nan,
            "front_dev_max_delayed": d.get("front_max_abs_deviation_T_1_3_delayed") or math.nan,
            "height_dev_max": d["height_max_abs_deviation_tau_le_3"] or math.nan}


POST_PROCESSING = PostProcessing(
    kind="dam_break", missing=missing, after_run=after_run, compare=compare_section,
    experiment_error=experiment_error, vof_report=foam_report,
    experiment="RMS relative deviation from Martin & Moyce (front T in [1,3], height tau <= 3)")
