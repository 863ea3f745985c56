"""``sphvof study cost SCENE``: what accuracy costs in time.

For each solver a resolution ladder of ``levels`` levels, halving the SPH particle spacing dx and
the VOF cell size from the coarsest one; every level records wall time, particles or cells,
steps and peak memory, and its error:

- ``e_exp``   against the experiment, where the post-processing of the scene's kind
              (``[report] kind``, compare.postprocess) has one: for the dam break, the RMS of the
              relative deviations (simulated - experiment)/experiment of the surge front at
              Martin & Moyce's tabulated T = t sqrt(2g/L) in [1, 3] and of the residual column
              height at the tabulated tau = t sqrt(g/L) <= 3;
- ``e_self``  against the finest level of the same method, and ``e_other`` against the finest
              level of the other method: the mean of the relative L2 errors
              (compare.metrics.relative_l2) of the front series and the depth series on the
              reference's time grid (t >= 0.05 s, where both are defined).

The series are the scene's first front band and the depth at its first section (for the dam
break: the surge and the residual column).

With wall sensors (``[[outputs.sensors]]``) every level also records each sensor's impact
peak and impulse (compare.sensors.impact_metrics; the ladder table shows the first sensor's), so
that the study shows whether wall loads converge with refinement. A sensor's impulse is taken
over one duration at every level of both solvers, the finest VOF level's event at that sensor
(as ``sphvof compare`` takes both impulses over VOF's event: SPH's record rings about zero after
an impact, and its own event would end at the first dip); each record's own event without a VOF
ladder. With both ladders the wall-load table gives, per sensor, the finest levels' peaks and
impulses and their ratios SPH / VOF.

From the three finest levels the observed order p and Roache's GCI of two scalars (the front
position at ``FRONT_T`` and the column height at ``HEIGHT_T``, :mod:`.convergence`), and of
every sensor's peak and impulse, and the least-squares slope of log e_self against log h.
The Pareto chart plots e_exp (or e_other where the scene has no experiment) against the run's
wall time (``run_wall_s``: the solver call as ``sphvof run`` makes it, SPH compilation and
output included, VOF meshing included).
A point is Pareto-optimal when no other run of the study is both faster and more accurate.

The defaults of the ladder (coarsest dx and cell, simulated time, option level) are the scene's
``[report.cost]`` table; the options of ``sphvof study cost`` override them.

The option sweep runs SPH at one level (``option_dx``) with one change each against the
scene's own physics (summation density instead of continuity + delta-SPH, no delta-SPH, cubic
spline, repulsive walls, artificial viscosity alphas).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .convergence import observed_order, slope_order
from .runs import RunSpec, run_all

FRONT_T, HEIGHT_T = 0.2, 0.3     # [s] the GCI scalars (dam break: mid-surge, mid-collapse)
T_MIN = 0.05                     # [s] series errors from here (the front is not defined before)
NO_LOAD = {"peak": math.nan, "impulse": math.nan, "event": math.nan}


@dataclass(frozen=True)
class CostPlan:
    scene: str
    preset: str | None
    overrides: tuple[str, ...]
    levels: int
    sph_dx: float
    cell: float
    end_time: float
    option_dx: float | None
    solvers: tuple[str, ...]

    def common(self) -> tuple[str, ...]:
        # field output only at the start and the end: the study reads the sampled series
        return tuple(self.overrides) + (f"numerics.end_time={self.end_time!r}",
                                        f"outputs.interval={self.end_time!r}")

    def ladder(self, solver: str) -> list[float]:
        c = self.sph_dx if solver == "sph" else self.cell
        return [round(c / 2 ** k, 10) for k in range(self.levels)]

    def specs(self, scene) -> tuple[list[RunSpec], list[RunSpec]]:
        lad = []
        for solver in self.solvers:
            for k, res in enumerate(self.ladder(solver)):
                lad.append(RunSpec(solver, self.scene, res, self.preset, self.common(),
                                   label=f"{solver} L{k} {res * 1000:g} mm"))
        opts = []
        if self.option_dx and "sph" in self.solvers:
            for name, ov in option_variants(scene):
                opts.append(RunSpec("sph", self.scene, self.option_dx, self.preset, self.common() + ov,
                                    label=f"option: {name}"))
        return lad, opts


def make_plan(scene_name: str, preset=None, overrides=(), levels: int = 4, sph_dx=None, cell=None,
              end_time=None, option_dx=None, options: bool = True, solvers=("sph", "foam")) -> tuple[CostPlan, object]:
    from scenes import SceneError, load_scene
    base = load_scene(scene_name, preset=preset, overrides=list(overrides))
    if not base.outputs.fronts and not base.outputs.sections:
        raise SceneError(f"scene {base.name!r}: the cost study measures fronts and sections; "
                         "allowed: a scene with outputs.fronts or outputs.sections")
    if levels < 3:
        raise SceneError(f"--levels {levels}: allowed: 3 or more (the observed order needs three levels)")
    d = base.report.cost                # 0: derived from the scene
    import foam_cases
    sph_dx = sph_dx or d.sph_dx or base.numerics.dx * 2 ** (levels - 2)
    cell = cell or d.cell or foam_cases.default_cell(base) * 2 ** (levels - 2)
    end_time = end_time or d.end_time or base.numerics.end_time
    if options and option_dx is None:
        option_dx = d.option_dx or round(sph_dx / 4, 10)
    for name, v in (("--sph-dx", sph_dx), ("--cell", cell), ("--end-time", end_time)):
        if not v > 0:
            raise SceneError(f"{name} {v!r}: allowed: a positive number")
    plan = CostPlan(scene_name, preset, tuple(overrides), levels, sph_dx, cell, end_time,
                    option_dx if options else None, tuple(solvers))
    return plan, base


def option_variants(scene) -> list[tuple[str, tuple[str, ...]]]:
    """(name, overrides) of the SPH option sweep, each one change against the scene's physics;
    the changes are data (cost_options.toml), so no effect is named here."""
    import tomllib

    from sph.numerics import water_height
    options = tomllib.loads((Path(__file__).parent / "cost_options.toml").read_text())
    have = set(scene.effects.enabled())
    fill = {"other_kernel": "cubic_spline" if scene.numerics.kernel.value != "cubic_spline" else "wendland_c2",
            # Liu & Liu (2003): D ~ 5 g H, as the paper preset
            "liu_D": f"{5 * math.hypot(*scene.fluid.g) * water_height(scene):.4g}"}
    out = [("scene physics (baseline)", ())]
    for v in options.get("variant", []):
        if not set(v.get("when", [])) <= have or set(v.get("unless", [])) & have:
            continue
        if v.get("any") and not set(v["any"]) & have:
            continue
        overrides = tuple(f"effects.{n}=off" for n in v.get("off", []) if n in have)
        overrides += tuple(o.format(**fill) for o in v.get("set", []))
        out.append((v["name"].format(**fill), overrides))
    for sw in options.get("sweep", []):
        params = getattr(scene.effects, sw["effect"], None)
        if params is None:
            continue
        for value in sw["values"]:
            if abs(value - getattr(params, sw["key"])) > 1e-12:
                out.append((sw["name"].format(value=f"{value:g}"),
                            (f"effects.{sw['effect']}.{sw['key']}={value:g}",)))
    return out


# ----------------------------------------------------------------------------------------------
def series_of(result: dict, scene) -> dict | None:
    """{'t', 'front', 'height'} of a run (SPH or VOF): the scene's first front band and the depth
    at its first section, or None when it wrote none."""
    run = Path(result["folder"]) / "run"
    try:
        if result["solver"] == "sph":
            return _sph_series(run, scene)
        if result.get("status") != "ok":
            return None
        from foam_cases import front_and_height
        res = front_and_height(run, scene)
        t = np.asarray(res["t"])
        none = np.full(len(t), np.nan)
        front = np.asarray(res["front"]) if scene.outputs.fronts else none
        height = res["heights"][scene.outputs.sections[0].name] if scene.outputs.sections else none
        return {"t": t, "front": front, "height": np.asarray(height)}
    except (OSError, KeyError, ValueError):
        return None


def _sph_series(run: Path, scene) -> dict:
    """The SPH run's front (fronts.csv) and section depth (sections.csv) on the front's sample
    times (the section's where the scene has no front)."""
    import csv
    o = scene.outputs
    with open(run / "fronts.csv", newline="") as fh:
        fronts = [r for r in csv.DictReader(fh) if o.fronts and r["front"] == o.fronts[0].name]
    with open(run / "sections.csv", newline="") as fh:
        depth = {float(r["t"]): float(r["depth"]) for r in csv.DictReader(fh)
                 if o.sections and r["section"] == o.sections[0].name}
    if fronts:
        t = np.array([float(r["t"]) for r in fronts])
        front = np.array([float(r["x"]) for r in fronts])
    else:
        t = np.array(sorted(depth))
        front = np.full(len(t), np.nan)
    return {"t": t, "front": front, "height": np.array([depth.get(v, np.nan) for v in t])}


def sensor_loads(result: dict, scene, windows: dict[str, float] | None = None) -> dict[str, dict]:
    """Each wall sensor's impact peak [Pa], impulse [Pa s] and event duration [s] of a run,
    {sensor: {"peak", "impulse", "event"}}: the impulse over ``windows[sensor]`` [s] from the
    event's start where given, else over the record's own event; NaN for a sensor the run did
    not record."""
    out = {s.name: dict(NO_LOAD) for s in scene.outputs.sensors}
    if not out:
        return out
    from compare.sensors import impact_metrics, read_foam_sensors, read_sph_sensors
    run = Path(result["folder"]) / "run"
    try:
        rec = read_sph_sensors(run) if result["solver"] == "sph" else read_foam_sensors(run, scene)
    except (OSError, ValueError):
        return out
    for name in out:
        if name in rec:
            m = impact_metrics(rec[name].t, rec[name].p, (windows or {}).get(name))
            out[name] = {"peak": m["peak"], "impulse": m["impulse"], "event": m["t_end"] - m["t_start"]}
    return out


def first_sensor_columns(loads: dict[str, dict]) -> dict:
    """The ladder table's sensor columns: the first sensor's peak, impulse and event."""
    first = next(iter(loads.values()), NO_LOAD)
    return {"sensor_peak": first["peak"], "sensor_impulse": first["impulse"], "sensor_event": first["event"]}


def wall_load_rows(by_method: dict[str, list[dict]], loads: dict[str, dict], scene) -> list[dict]:
    """Per sensor, the finest level of each solver: both peaks, both impulses (over the finest
    VOF level's event) and the ratios SPH / VOF; empty without both ladders."""
    from compare.sensors import safe_ratio
    if not (by_method.get("sph") and by_method.get("foam")):
        return []
    a, b = by_method["sph"][-1], by_method["foam"][-1]
    rows = []
    for s in scene.outputs.sensors:
        la, lb = loads[a["key"]][s.name], loads[b["key"]][s.name]
        rows.append({"sensor": s.name, "sph_mm": a["resolution"] * 1000, "foam_mm": b["resolution"] * 1000,
                     "sph_peak": la["peak"], "foam_peak": lb["peak"], "peak_ratio": safe_ratio(la["peak"], lb["peak"]),
                     "sph_impulse": la["impulse"], "foam_impulse": lb["impulse"],
                     "impulse_ratio": safe_ratio(la["impulse"], lb["impulse"]), "window": lb["event"]})
    return rows


def exp_error(s: dict | None, scene) -> dict:
    """e_exp and the largest deviations against the experiment of the scene's kind (module
    docstring); NaN where the kind has no experiment or the scene lacks what it needs."""
    post = _experiment(scene)
    if post is None:
        return {"e_exp": math.nan, "front_dev_max": math.nan, "front_dev_max_delayed": math.nan,
                "height_dev_max": math.nan}
    return post.experiment_error(s, scene)


def _experiment(scene):
    """The scene kind's post-processing when it has an experiment to measure against, else None."""
    from compare import postprocess
    post, _ = postprocess.usable(scene)
    return post if post is not None and post.experiment_error is not None else None


def series_error(a: dict | None, ref: dict | None) -> float:
    """Mean relative L2 of front and height of ``a`` against ``ref`` on ref's times >= T_MIN."""
    from compare.metrics import relative_l2
    if a is None or ref is None:
        return math.nan
    t = ref["t"][ref["t"] >= T_MIN]
    errs = []
    for q in ("front", "height"):
        oka, okr = np.isfinite(a[q]), np.isfinite(ref[q])
        if oka.sum() < 2 or okr.sum() < 2:
            continue
        tt = t[(t >= a["t"][oka].min()) & (t <= a["t"][oka].max())]
        if len(tt) < 2:
            continue
        errs.append(relative_l2(np.interp(tt, a["t"][oka], a[q][oka]), np.interp(tt, ref["t"][okr], ref[q][okr])))
    return float(np.mean(errs)) if errs else math.nan


def value_at(s: dict | None, q: str, t: float) -> float:
    if s is None:
        return math.nan
    ok = np.isfinite(s[q])
    if ok.sum() < 2 or not (s["t"][ok].min() <= t <= s["t"][ok].max()):
        return math.nan
    return float(np.interp(t, s["t"][ok], s[q][ok]))


def pareto_flags(points: list[tuple[float, float]]) -> list[bool]:
    """True for each (time, error) point that no other point beats in both (ties allowed)."""
    out = []
    for i, (t, e) in enumerate(points):
        if not (math.isfinite(t) and math.isfinite(e)):
            out.append(False)
            continue
        dominated = any(j != i and math.isfinite(t2) and math.isfinite(e2) and t2 <= t and e2 <= e
                        and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points))
        out.append(not dominated)
    return out


def analyse(plan: CostPlan, scene, ladder_results: list[dict], option_results: list[dict]) -> dict:
    series = {r["key"]: series_of(r, scene) for r in ladder_results + option_results}
    by_method = {s: [r for r in ladder_results if r["solver"] == s] for s in plan.solvers}
    finest = {s: series[rs[-1]["key"]] if rs else None for s, rs in by_method.items()}
    # the impulses' common duration, per sensor: the finest VOF level's event (module docstring)
    windows = None
    if by_method.get("foam"):
        windows = {name: m["event"] for name, m in sensor_loads(by_method["foam"][-1], scene).items()
                   if math.isfinite(m["event"])}
    loads = {r["key"]: sensor_loads(r, scene, windows) for r in ladder_results + option_results}
    rows, conv = [], []
    for solver, rs in by_method.items():
        other = next((o for o in plan.solvers if o != solver), None)
        for k, r in enumerate(rs):
            s = series[r["key"]]
            row = _row(r, solver, k, scene, s) | first_sensor_columns(loads[r["key"]])
            row["e_self"] = series_error(s, finest[solver]) if k < len(rs) - 1 else 0.0
            row["e_other"] = series_error(s, finest[other]) if other else math.nan
            rows.append(row)
        h = [r["resolution"] for r in rs]
        for q, t in (("front", FRONT_T), ("height", HEIGHT_T)):
            f = [value_at(series[r["key"]], q, t) for r in rs]
            if len(f) >= 3:
                oo = observed_order(f[-1], f[-2], f[-3], r=h[-2] / h[-1])
                conv.append({"method": solver, "quantity": f"{q}(t = {t:g} s) [m]",
                             "h_fine": h[-1], **oo})
        for sensor in scene.outputs.sensors:
            for key, what in (("peak", "peak [Pa]"), ("impulse", "impulse [Pa s]")):
                f = [loads[r["key"]][sensor.name][key] for r in rs]
                if len(f) >= 3:
                    oo = observed_order(f[-1], f[-2], f[-3], r=h[-2] / h[-1])
                    conv.append({"method": solver, "h_fine": h[-1], **oo,
                                 "quantity": f"{sensor.name} {what}"})
        es = [rw["e_self"] for rw in rows if rw["method"] == solver][:-1]
        conv.append({"method": solver, "quantity": "slope of log e_self vs log h", "h_fine": h[-1],
                     "p": slope_order(h[:-1], es), "kind": "least squares",
                     "f1": math.nan, "f2": math.nan, "f3": math.nan, "r": 2.0, "f_ext": math.nan,
                     "gci_fine": math.nan, "gci_coarse": math.nan, "asymptotic": math.nan})
    opts = []
    for r in option_results:
        s = series[r["key"]]
        row = _row(r, "sph", None, scene, s) | first_sensor_columns(loads[r["key"]])
        row["option"] = r["label"].removeprefix("option: ")
        row["e_other"] = series_error(s, finest.get("foam")) if "foam" in plan.solvers else math.nan
        opts.append(row)
    metric = "e_exp" if any(math.isfinite(r["e_exp"]) for r in rows) else "e_other"
    flags = pareto_flags([(r["wall_s"], r[metric]) for r in rows + opts])
    for r, f in zip(rows + opts, flags):
        r["pareto"] = f
    return {"levels": rows, "options": opts, "convergence": conv, "metric": metric,
            "wall_loads": wall_load_rows(by_method, loads, scene)}


def _row(r: dict, solver: str, level, scene, s) -> dict:
    return {"method": solver, "level": level, "resolution_mm": r["resolution"] * 1000,
            "resolution": r["resolution"], "size": r.get("size"), "size_unit": r.get("size_unit"),
            "steps": r.get("steps"), "wall_s": r.get("run_wall_s", math.nan), "solver_s": r.get("solver_s"),
            "compile_s": r.get("compile_s"), "process_wall_s": r.get("process_wall_s"),
            "peak_rss_mb": r.get("peak_rss_mb"), "status": r.get("status"), **exp_error(s, scene)}


# ----------------------------------------------------------------------------------------------
LEVEL_COLS = [("method", "method", "{}"), ("level", "level", "{}"), ("resolution_mm", "dx/cell [mm]", "{:g}"),
              ("size", "particles/cells", "{}"), ("steps", "steps", "{}"), ("wall_s", "wall [s]", "{:.1f}"),
              ("solver_s", "solver [s]", "{:.1f}"), ("peak_rss_mb", "peak RSS [MB]", "{:.0f}"),
              ("front_dev_max", "front max dev", "{:.1%}"),
              ("front_dev_max_delayed", "front max dev, delayed", "{:.1%}"),
              ("height_dev_max", "height max dev", "{:.1%}"),
              ("sensor_peak", "sensor peak [Pa]", "{:.4g}"), ("sensor_impulse", "sensor impulse [Pa s]", "{:.4g}"),
              ("e_exp", "e_exp", "{:.3f}"), ("e_self", "e_self", "{:.3f}"), ("e_other", "e_other", "{:.3f}"),
              ("pareto", "Pareto", "{}"), ("status", "status", "{}")]
OPTION_COLS = [("option", "option", "{}")] + [c for c in LEVEL_COLS if c[0] not in ("method", "level", "e_self")]
WALL_LOAD_COLS = [("sensor", "sensor", "{}"), ("sph_mm", "SPH dx [mm]", "{:g}"), ("foam_mm", "VOF cell [mm]", "{:g}"),
                  ("sph_peak", "SPH peak [Pa]", "{:.4g}"), ("foam_peak", "VOF peak [Pa]", "{:.4g}"),
                  ("peak_ratio", "peak SPH / VOF", "{:.2f}"), ("sph_impulse", "SPH impulse [Pa s]", "{:.4g}"),
                  ("foam_impulse", "VOF impulse [Pa s]", "{:.4g}"), ("impulse_ratio", "impulse SPH / VOF", "{:.2f}"),
                  ("window", "impulse window [s]", "{:.4g}")]
CONV_COLS = [("method", "method", "{}"), ("quantity", "quantity", "{}"), ("f3", "f3 (coarse)", "{:.4g}"),
             ("f2", "f2", "{:.4g}"), ("f1", "f1 (fine)", "{:.4g}"), ("p", "observed order p", "{:.2f}"),
             ("kind", "convergence", "{}"), ("f_ext", "Richardson f_ext", "{:.4g}"),
             ("gci_fine", "GCI_fine", "{:.2%}"), ("asymptotic", "GCI32/(r^p GCI21)", "{:.2f}")]


def fmt(v, f: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    try:
        return f.format(v)
    except (ValueError, TypeError):
        return str(v)


def markdown(rows: list[dict], cols) -> str:
    head = "| " + " | ".join(c[1] for c in cols) + " |"
    sep = "|" + "|".join("---" for _ in cols) + "|"
    body = ["| " + " | ".join(fmt(r.get(c[0]), c[2]) for c in cols) + " |" for r in rows]
    return "\n".join([head, sep] + body)


def write_csv(path: Path, rows: list[dict], cols) -> None:
    """A study table (one row per dict, the columns ``cols``) through the writer of every series,
    ``scenes.provenance.write_csv``; floats to 6 significant digits, a missing value empty."""
    from scenes.provenance import write_csv as write_table
    write_table(path, [c[0] for c in cols],
                [["" if r.get(c[0]) is None else (f"{r[c[0]]:.6g}" if isinstance(r[c[0]], float) else r[c[0]])
                  for c in cols] for r in rows])


def pareto_chart(path: Path, res: dict, scene) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    metric = res["metric"]
    fig, ax = plt.subplots(figsize=(7, 5))
    style = {"sph": ("o-", "C0", "SPH"), "foam": ("s-", "C1", "interFoam (VOF)")}
    for m, (mk, col, name) in style.items():
        rs = [r for r in res["levels"] if r["method"] == m and math.isfinite(r["wall_s"]) and math.isfinite(r[metric])]
        if not rs:
            continue
        ax.plot([r["wall_s"] for r in rs], [r[metric] for r in rs], mk, color=col, label=f"{name} ladder")
        for r in rs:
            ax.annotate(f"{r['resolution_mm']:g} mm", (r["wall_s"], r[metric]), textcoords="offset points",
                        xytext=(4, 4), fontsize=8, color=col)
    op = [r for r in res["options"] if math.isfinite(r["wall_s"]) and math.isfinite(r[metric])]
    if op:
        ax.plot([r["wall_s"] for r in op], [r[metric] for r in op], "^", color="C2", mfc="none",
                label="SPH options (one level)")
        for r in op:
            ax.annotate(r["option"], (r["wall_s"], r[metric]), textcoords="offset points", xytext=(4, -8),
                        fontsize=6, color="C2")
    pts = sorted((r["wall_s"], r[metric]) for r in res["levels"] + res["options"] if r.get("pareto"))
    if pts:
        ax.step([p[0] for p in pts], [p[1] for p in pts], where="post", color="k", lw=0.8, ls="--",
                label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    post = _experiment(scene)
    what = (post.experiment if metric == "e_exp" and post is not None
            else "relative L2 against the other method's finest level")
    ax.set(xlabel="wall time of the run [s]", ylabel=metric + ": " + what.split(" (")[0],
           title=f"{scene.name}: error against wall time")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def wall_load_figure(path: Path, ladder_results: list[dict], scene) -> Path | None:
    """Each sensor's record at the finest SPH and VOF levels (compare.sensors.sensor_figure, the
    impulses over VOF's event); None without both ladders or without sensors."""
    from compare.sensors import read_foam_sensors, read_sph_sensors, sensor_figure, sensor_rows
    sph = [r for r in ladder_results if r["solver"] == "sph" and r.get("status") != "failed"]
    foam = [r for r in ladder_results if r["solver"] == "foam" and r.get("status") == "ok"]
    if not (sph and foam and scene.outputs.sensors):
        return None
    a = read_sph_sensors(Path(sph[-1]["folder"]) / "run")
    b = read_foam_sensors(Path(foam[-1]["folder"]) / "run", scene)
    labels = (f"SPH {sph[-1]['resolution'] * 1000:g} mm", f"VOF {foam[-1]['resolution'] * 1000:g} mm")
    return sensor_figure(a, b, scene, path, sensor_rows(a, b, scene), labels=labels)


def run_cost(plan: CostPlan, scene, out: Path, cache: Path, scheduler=None, workers: int = 1,
             quiet: bool = False) -> dict:
    """Run (or reuse) every run of the plan and write the study folder; return the summary."""
    from scenes import scene_to_dict
    from scenes.provenance import atomic_folder, code_version, write_json
    lad, opts = plan.specs(scene)
    oc = run_all(lad + opts, cache, scheduler=scheduler, workers=workers, quiet=quiet, desc="cost study")
    lad_res, opt_res = oc.results[:len(lad)], oc.results[len(lad):]
    res = analyse(plan, scene, lad_res, opt_res)
    with atomic_folder(Path(out)) as tmp:
        write_csv(tmp / "levels.csv", res["levels"], LEVEL_COLS)
        write_csv(tmp / "options.csv", res["options"], OPTION_COLS)
        write_csv(tmp / "convergence.csv", res["convergence"], CONV_COLS)
        pareto_chart(tmp / "pareto.png", res, scene)
        loads_png = wall_load_figure(tmp / "wall_loads.png", lad_res, scene)
        md = [f"# Cost study: {scene.name} ({scene.preset or '-'})", "",
              f"Simulated time {plan.end_time:g} s; {plan.levels} levels per method; SPH dx from "
              f"{plan.sph_dx * 1000:g} mm, VOF cell from {plan.cell * 1000:g} mm, halved each level.", "",
              "## Resolution ladder", "", markdown(res["levels"], LEVEL_COLS), "",
              "## Observed order and GCI (three finest levels)", "", markdown(res["convergence"], CONV_COLS), ""]
        if res["wall_loads"]:
            md += ["## Wall loads at the finest levels", "", markdown(res["wall_loads"], WALL_LOAD_COLS), ""]
            md += ["The finest levels' records: wall_loads.png.", ""] if loads_png else []
        if res["options"]:
            md += [f"## SPH options at dx = {plan.option_dx * 1000:g} mm", "", markdown(res["options"], OPTION_COLS), ""]
        md += ["Definitions: docs/studies.md. Pareto chart: pareto.png.", ""]
        (tmp / "cost.md").write_text("\n".join(md))
        summary = {"plan": plan.__dict__, "scene": scene_to_dict(scene), "code_version": code_version(),
                   "computed_runs": oc.computed, "total_runs": len(oc.results), **res,
                   "runs": [{"label": r["label"], "key": r["key"], "folder": r["folder"]} for r in oc.results]}
        write_json(tmp / "study.json", summary)
    return summary

