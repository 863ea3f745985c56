"""``sphvof study stability``: hard cases with pass/fail criteria.

The cases (which scenes, at which resolutions, with which overrides) are data, in
``stability_cases.toml`` beside this module; the criteria of each kind of case are here.

Every SPH case is checked from what the solver wrote (its VTU frames, ``last_good.vtu`` and
``meta.json``), so "never writes NaN" is tested on the files themselves:

- finite       every written position, velocity, pressure and density is finite;
- penetration  no fluid particle on a wall's solid side (the solver's own solid raster,
               sph.solver.solid_raster: cells of dx/4 behind each wall line) in any frame;
- mass         the SPH mass is exact: |M_end / M_0 - 1| <= 1e-12 (fixed particle masses; the bound
               is round-off of the sum) and the number of fluid particles does not change
               (closed scenes only; open ones report n/a);
- density      the 99th percentile of |rho/rho0 - 1| over the fluid particles, at the worst
               frame, is at most 3 % (weakly compressible SPH aims at ~1 %; the percentile leaves
               out the few particles of a splash or a water-hammer impact, whose peak is reported);
- energy       (hydrostatic tank) the total energy E = sum m (|v|^2/2 - g.x + e(rho)), e the
               Tait fluid's elastic energy per unit mass (zero at rho0), never exceeds E(0) by
               more than 1e-4 M g H (M the water's mass, H its depth): water at rest can only
               lose energy (the mechanical part alone trades with the elastic one as the tank
               settles);
- at rest       (a tank of still water, ``at_rest``) the largest fluid speed in any frame is at
               most 2 % of sqrt(g H): the initial layout holds the water still at any dx;
- surge return (the dam-break sweep) the surge's second wall impact happened before the run's end:
               the depth at the left-wall section (``surge_section``) rises 5 % of the column's
               height H above its lowest value so far, when the wave reflected from the right wall
               arrives back at the left one (:func:`surge_return`).

Cases where the solver is expected to stop (dt far above the stable limit) pass when the run
either completes with every criterion met or stops with a diagnosis (``SimulationUnstable``:
status ``unstable``, criterion and message in meta.json) and no non-finite value in its files.
The VOF case passes when interFoam completes and the water volume, counting what left through
the open top (foam_cases.water_balance), stays within 0.5 % of its initial value at every step.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .runs import RunSpec, run_all

DENSITY_BOUND = 0.03
ENERGY_BOUND = 1e-4
REST_BOUND = 0.02
MASS_BOUND = 1e-12
VOLUME_BOUND = 0.005
CASES = Path(__file__).with_name("stability_cases.toml")    # which scenes, at which resolutions
KINDS = ("sph", "dt", "lowc0", "repulsive", "foam", "coarse")


@dataclass
class Case:
    name: str
    what: str
    specs: list[RunSpec]
    kind: str                      # one of KINDS: which criteria judge it
    skip: str | None = None
    extra: dict = field(default_factory=dict)


def cases(quick: bool, path: Path = CASES, only: str | None = None) -> list[Case]:
    """The suite of ``path`` (stability_cases.toml: its header says what a case holds);
    ``quick`` = the low-resolution subset of the default test suite; ``only``: the cases whose
    name contains it (case-insensitive)."""
    import tomllib

    from scenes import SceneError
    try:
        table = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise SceneError(f"{path}: cannot read the stability cases ({err}); allowed: a TOML file of "
                         "[[case]] tables") from None
    out = []
    for i, c in enumerate(table.get("case", [])):
        where = f"{Path(path).name}: case[{i}]"
        if c.get("kind") not in KINDS:
            raise SceneError(f"{where}.kind: {c.get('kind')!r}; allowed: {', '.join(KINDS)}")
        for g in _grid(c, quick, where):
            for factor in c.get("factors", [None]):
                out.append(_case(c, quick, factor, where, g))
    if only is not None:
        out = [c for c in out if only.lower() in c.name.lower()]
    return out


GRID_KEYS = {"W", "H", "L", "dx"}


def _grid(c: dict, quick: bool, where: str) -> list[dict | None]:
    """A case with ``grid`` (a dam break's column W x H in a tank L long, and its dx levels): the
    values of each of its runs (W, H, L, aspect = H/W, wall = wall_factor H, dx, and end_time =
    collapse_factor sqrt(H/g) + surge_factor (2 L - W) / (2 sqrt(g H)), g of the case's scene),
    one per dx of the suite (a grid row without dx levels in this suite gives none); ``[None]``
    for a case without."""
    if "grid" not in c:
        return [None]
    from scenes import SceneError, load_scene
    for k in ("collapse_factor", "surge_factor", "wall_factor"):
        if not isinstance(c.get(k), (int, float)) or c[k] < 0 or (k != "collapse_factor" and c[k] == 0):
            raise SceneError(f"{where}.{k}: {c.get(k)!r}; allowed: a positive number "
                             f"({'or 0, ' if k == 'collapse_factor' else ''}a case with grid needs it)")
    g = math.hypot(*load_scene(c["runs"][0]["scene"], preset=c["runs"][0].get("preset")).fluid.g)
    out = []
    for k, row in enumerate(c["grid"]):
        key = f"{where}.grid[{k}]"
        if set(row) != GRID_KEYS:
            raise SceneError(f"{key}: keys {sorted(row)}; allowed: exactly {', '.join(sorted(GRID_KEYS))}")
        W, H, L = (float(row[x]) for x in ("W", "H", "L"))
        if not 0 < W < L or H <= 0:
            raise SceneError(f"{key}: W = {W:g}, H = {H:g}, L = {L:g}; allowed: 0 < W < L, H > 0")
        levels = _choice(row["dx"], quick, f"{key}.dx")
        levels = [] if levels is None else (levels if isinstance(levels, list) else [levels])
        for dx in levels:
            out.append({"W": W, "H": H, "L": L, "aspect": H / W, "wall": c["wall_factor"] * H, "dx": float(dx),
                        "end_time": round(c["collapse_factor"] * math.sqrt(H / g)
                                          + c["surge_factor"] * (2 * L - W) / (2 * math.sqrt(g * H)), 3)})
    return out


def _choice(value, quick: bool, key: str):
    """A number, or {quick, full}: the one of this suite (None where it has none)."""
    if isinstance(value, dict):
        unknown = set(value) - {"quick", "full"}
        if unknown:
            from scenes import SceneError
            raise SceneError(f"{key}: {sorted(unknown)[0]!r}: unknown key; allowed: quick, full")
        return value.get("quick" if quick else "full")
    return value


def _case(c: dict, quick: bool, factor, where: str, grid: dict | None = None) -> Case:
    from scenes import SceneError, builtin_names, load_scene
    from sph.numerics import derive
    grid = grid or {}
    name = c["name"].format(factor=factor, **grid, dx_mm=grid.get("dx", 0.0) * 1000)
    runs = c.get("runs", [])
    if not runs:
        raise SceneError(f"{where}: no [[case.runs]]; allowed: one or more runs")
    scene_name = runs[0]["scene"]
    if scene_name not in builtin_names() and not Path(scene_name).is_file():
        return Case(name, scene_name, [], c["kind"],
                    skip=f"scene {scene_name!r} is not a built-in scene yet (scenes/builtin/{scene_name}.toml); "
                         "the case runs once it is")
    specs, values = [], None
    for j, r in enumerate(runs):
        key = f"{where}.runs[{j}]"
        solver = r.get("solver", "sph")
        if solver not in ("sph", "foam"):
            raise SceneError(f"{key}.solver: {solver!r}; allowed: sph, foam")
        base = load_scene(r["scene"], preset=r.get("preset"))
        res = grid.get("dx") or _choice(r.get("dx" if solver == "sph" else "cell"), quick, key)
        if res is None and "dx_scale" in r:
            res = base.numerics.dx * _choice(r["dx_scale"], quick, f"{key}.dx_scale")
        if res is None:
            raise SceneError(f"{key}: no resolution; allowed: dx (SPH) or cell (VOF) in metres, or dx_scale")
        end = (grid.get("end_time") or _choice(r.get("end_time"), quick, f"{key}.end_time")
               or base.numerics.end_time)
        v = {**grid, "scene": r["scene"], "dx": res, "dx_mm": res * 1000, "cell": res, "cell_mm": res * 1000,
             "end_time": end, "factor": factor}
        if factor is not None:
            # the acoustic limit of derive() at this dx, before the run's own overrides
            at = load_scene(r["scene"], preset=r.get("preset"), overrides=[f"numerics.dx={res}"])
            v["limit"] = derive(at).dt_limits["acoustic"]
            v["dt"] = v["limit"] * factor
        values = values or v
        ov = tuple(o.format(**v) for o in r.get("set", []))
        # SPH in the Dask worker's process (its compiled loops are reused); VOF in its own: gmsh
        # needs a main thread
        specs.append(RunSpec(solver, r["scene"], res, r.get("preset"), ov, label=r.get("label", "").format(**v),
                             isolate=solver == "foam"))
    extra = {k: c[k] for k in ("energy", "jet", "surge_section", "at_rest") if k in c}
    if factor is not None:
        extra["factor"] = factor
    if grid:
        extra["grid"] = {k: grid[k] for k in ("W", "H", "L", "aspect", "wall", "dx", "end_time")}
    return Case(name, c["what"].format(**values), specs, c["kind"], extra=extra)


# ----------------------------------------------------------------------------------------------
def frames(run: Path) -> list[dict]:
    """Every VTU the run wrote (fields in order, then last_good.vtu), as dicts of arrays."""
    import meshio
    run = Path(run)
    meta = json.loads((run / "meta.json").read_text())
    files = [(t, run / f) for t, f in zip(meta["outputs"]["times"], meta["outputs"]["fields"])]
    if (run / "last_good.vtu").exists():
        files.append((meta["diagnosis"]["last_good"]["t"], run / "last_good.vtu"))
    out = []
    for t, f in files:
        m = meshio.read(f)
        d = {k: np.asarray(v) for k, v in m.point_data.items()}
        d["x"], d["y"] = m.points[:, 0], m.points[:, 1]
        d["t"] = float(t)
        out.append(d)
    return out


def surge_return(run: Path, section: str, height: float, rise: float = 0.05) -> float:
    """The time the surge reflected from the right wall arrives back at the left one: the first
    time the depth at ``section`` (next to the left wall) exceeds its lowest value so far by
    ``rise`` x ``height``; NaN when it never does (the run ended before, or has no such section)."""
    import csv as _csv
    f = Path(run) / "sections.csv"
    if not f.is_file():
        return math.nan
    with open(f, newline="") as fh:
        rows = [(float(r["t"]), float(r["depth"])) for r in _csv.DictReader(fh) if r["section"] == section]
    low = math.inf
    for t, d in rows:
        if not math.isfinite(d):
            continue
        low = min(low, d)
        if d - low > rise * height:
            return t
    return math.nan


def sph_metrics(result: dict, scene) -> dict:
    from sph.effects import build_effects, common_values
    from sph.guards import solid_raster
    from sph.numerics import derive, water_height
    run = Path(result["folder"]) / "run"
    fr = frames(run)
    num = derive(scene, force=True)
    solid, sf = solid_raster(scene, num.support)
    rho0 = scene.fluid.rho0
    gx, gy = scene.fluid.g
    gamma = common_values(scene, build_effects(scene))["gamma"]
    B = rho0 * result["c0"] ** 2 / gamma
    m = result["mass_initial"] / max(result["fluid"], 1)
    finite, pen, counts, p99, peak, E, T, vmax = True, 0, [], [], [], [], [], 0.0
    for d in fr:
        fl = d["kind"] == 0
        arrs = [d["x"], d["y"], d["velocity"], d["pressure"], d["density"]]
        finite &= all(bool(np.isfinite(a).all()) for a in arrs)
        x, y = d["x"][fl], d["y"][fl]
        ix = np.floor((x - sf[0]) * sf[2]).astype(np.int64)
        iy = np.floor((y - sf[1]) * sf[2]).astype(np.int64)
        ok = (ix >= 0) & (ix < solid.shape[0]) & (iy >= 0) & (iy < solid.shape[1])
        pen += int(solid[ix[ok], iy[ok]].sum())
        counts.append(int(fl.sum()))
        dev = np.abs(d["density"][fl] / rho0 - 1.0)
        dev = dev[np.isfinite(dev)]
        p99.append(float(np.percentile(dev, 99)) if dev.size else math.nan)
        peak.append(float(dev.max()) if dev.size else math.nan)
        v = d["velocity"][fl]
        sp2 = v[:, 0] ** 2 + v[:, 1] ** 2
        vmax = max(vmax, float(np.sqrt(np.nanmax(sp2))) if sp2.size else 0.0)
        # total energy: kinetic + potential + the Tait fluid's elastic energy per unit mass
        # e(rho) = int p / rho^2 drho = B/rho0 [(rho/rho0)^(g-1) / (g-1) + rho0/rho - g/(g-1)]
        # (zero at rho0): settling under gravity trades potential for elastic energy
        rr = d["density"][fl] / rho0
        e_el = B / rho0 * (rr ** (gamma - 1.0) / (gamma - 1.0) + 1.0 / rr - gamma / (gamma - 1.0))
        E.append(m * float(np.sum(0.5 * sp2 - gx * x - gy * y + e_el)))
        T.append(d["t"])
    closed = not any(o.kind.value in ("inlet", "outlet") for o in scene.geometry.openings)
    mass_err = abs(result["mass_final"] / result["mass_initial"] - 1.0)
    H = water_height(scene)
    M = result["mass_initial"]
    e_scale = M * math.hypot(gx, gy) * H
    Ef = [e for e, t in zip(E, T)]
    return {"finite": finite, "penetrations": pen, "mass_rel_error": mass_err if closed else math.nan,
            "fluid_count_constant": (len(set(counts)) <= 1) if closed else None,
            "density_p99_max": float(np.nanmax(p99)) if p99 else math.nan,
            "density_peak": float(np.nanmax(peak)) if peak else math.nan,
            "energy_growth": (max(Ef) - Ef[0]) / e_scale if Ef else math.nan,
            "energy_change_end": (Ef[-1] - Ef[0]) / e_scale if Ef else math.nan,
            "max_speed": vmax, "c0": result["c0"], "t_end": result["t_end"], "frames": len(fr),
            "series": {"t": T, "E": [e / e_scale for e in Ef], "p99": p99}}


def near_wall(result: dict, scene) -> dict:
    """Near-wall numbers of a tank scene (bed y = 0, left wall x = 0, walls of the domain box):
    disorder = mean over frames (t > 0) of std(y)/dx of the fluid particles within 1.5 dx of the
    bed; penetration = fluid particles (summed over frames) closer than dx/4 to a wall line or
    beyond it; pressure noise = mean over frames and bed bins (4 dx wide, >= 3 particles) of
    std(p) of the fluid particles within 2 dx of the bed, over rho0 g H."""
    from sph.numerics import water_height
    fr = frames(Path(result["folder"]) / "run")
    dx = scene.numerics.dx
    (x0, y0), (x1, _) = scene.geometry.domain.lower, scene.geometry.domain.upper
    scale = scene.fluid.rho0 * math.hypot(*scene.fluid.g) * water_height(scene)
    dis, noise, close = [], [], 0
    for d in fr:
        if d["t"] <= 0:
            continue
        fl = d["kind"] == 0
        x, y, p = d["x"][fl], d["y"][fl], d["pressure"][fl]
        dist = np.minimum.reduce([y - y0, x - x0, x1 - x])
        close += int((dist < 0.25 * dx).sum())
        bed = y - y0 < 1.5 * dx
        if bed.sum() >= 3:
            dis.append(float(np.std(y[bed])) / dx)
        band = y - y0 < 2 * dx
        if band.sum() >= 3:
            b = np.floor((x[band] - x0) / (4 * dx)).astype(int)
            s = [np.std(p[band][b == k]) for k in np.unique(b) if (b == k).sum() >= 3]
            if s:
                noise.append(float(np.mean(s)) / scale)
    return {"bed_disorder": float(np.mean(dis)) if dis else math.nan,
            "near_wall_or_beyond": close,
            "bed_pressure_noise": float(np.mean(noise)) if noise else math.nan}


# ----------------------------------------------------------------------------------------------
def _crit(name, value, bound, ok, fmtv="{:.3g}") -> dict:
    return {"criterion": name, "value": value, "bound": bound, "pass": bool(ok), "fmt": fmtv}


def _generic(mt: dict, energy: bool = False) -> list[dict]:
    c = [_crit("finite (no NaN/Inf written)", mt["finite"], "True", mt["finite"], "{}"),
         _crit("wall penetrations", mt["penetrations"], "0", mt["penetrations"] == 0, "{}")]
    if math.isfinite(mt["mass_rel_error"]):
        c.append(_crit("|M/M0 - 1|", mt["mass_rel_error"], f"<= {MASS_BOUND:g}",
                       mt["mass_rel_error"] <= MASS_BOUND and mt["fluid_count_constant"], "{:.1e}"))
    c.append(_crit("density p99 |rho/rho0-1|", mt["density_p99_max"], f"<= {DENSITY_BOUND:.0%}",
                   mt["density_p99_max"] <= DENSITY_BOUND, "{:.2%}"))
    if energy:
        c.append(_crit("energy growth / (M g H)", mt["energy_growth"], f"<= {ENERGY_BOUND:g}",
                       mt["energy_growth"] <= ENERGY_BOUND, "{:.2e}"))
    return c


def evaluate(case: Case, results: list[dict]) -> dict:
    """Metrics, criteria and a verdict (PASS, FAIL, SKIP) for one case."""
    row = {"case": case.name, "setup": case.what, "criteria": [], "metrics": {}, "note": ""}
    if case.skip:
        return row | {"verdict": "SKIP", "note": case.skip}
    scenes = [s.resolved() for s in case.specs]
    r, scene = results[0], scenes[0]
    if case.kind == "foam":
        # conservation: the water in the domain plus what left through the open top
        v = r.get("volume_max_abs_balance_drift")
        c = [_crit("interFoam completed", r["status"], "ok", r["status"] == "ok", "{}"),
             _crit("max |(V + V_out)/V0 - 1|", v, f"<= {VOLUME_BOUND:.1%}", v is not None and v <= VOLUME_BOUND,
                   "{:.2e}")]
        row["metrics"] = {"cells": r.get("size"), "steps": r.get("steps"), "volume_max_abs_balance_drift": v,
                          "volume_max_abs_drift": r.get("volume_max_abs_drift")}
        note = (r.get("diagnosis") or {}).get("message", "")[:300]
        if r.get("volume_max_abs_drift") is not None:
            note = f"in-domain max |V/V0 - 1| {r['volume_max_abs_drift']:.2%} (splash out of the open top) " + note
        return row | {"criteria": c, "verdict": "PASS" if all(x["pass"] for x in c) else "FAIL", "note": note}
    mt = sph_metrics(r, scene)
    row["metrics"] = {k: v for k, v in mt.items() if k != "series"}
    row["series"] = mt["series"]
    row["status"] = r["status"]
    diag = (r.get("diagnosis") or {}).get("message", "")
    if case.kind in ("dt", "coarse"):
        clean = all(x["pass"] for x in _generic(mt))
        stopped = r["status"] == "unstable" and bool(diag) and mt["finite"]
        c = [_crit("completed clean, or stopped with a diagnosis and finite files",
                   "stopped" if r["status"] == "unstable" else ("clean" if clean else "completed with faults"),
                   "clean | stopped", clean or stopped, "{}"),
             _crit("finite (no NaN/Inf written)", mt["finite"], "True", mt["finite"], "{}")]
        if case.kind == "dt" and case.extra["factor"] > 1:
            warned = any("exceeds" in w for w in r.get("warnings", []))
            c.append(_crit("warned before the run (dt above the limit)", warned, "True", warned, "{}"))
        if case.kind == "dt" and case.extra["factor"] == 1:
            # at the limit the run must simply be good
            c = _generic(mt) + [_crit("run completed", r["status"], "ok", r["status"] == "ok", "{}")]
        row["note"] = diag or ("; ".join(r.get("warnings", []))[:200])
    elif case.kind == "lowc0":
        warned = any("compressibility" in w for w in r.get("warnings", []))
        mach = mt["max_speed"] / mt["c0"]
        c = [_crit("warned as a compressibility error", warned, "True", warned, "{}"),
             _crit("observed Mach max|v|/c0 (> 0.1: flow too fast for c0)", mach, "> 0.1 (expected)", mach > 0.1, "{:.2f}"),
             _crit("finite (no NaN/Inf written)", mt["finite"], "True", mt["finite"], "{}")]
        row["note"] = (diag + " " if diag else "") + "; ".join(w for w in r.get("warnings", []) if "compress" in w)
    elif case.kind == "repulsive":
        nw = [near_wall(x, s) for x, s in zip(results, scenes)]
        mt2 = [sph_metrics(x, s) for x, s in zip(results, scenes)]
        hi, lo = nw
        row["metrics"] = {"n1=12,n2=4": {**hi, "status": results[0]["status"], "t_end": results[0]["t_end"],
                                        "penetrations_raster": mt2[0]["penetrations"]},
                          "n1=4,n2=2": {**lo, "status": results[1]["status"], "t_end": results[1]["t_end"],
                                       "penetrations_raster": mt2[1]["penetrations"]}}
        row["series"] = mt2[1]["series"]
        worse = [hi["bed_disorder"] > lo["bed_disorder"],
                 hi["near_wall_or_beyond"] + mt2[0]["penetrations"] > lo["near_wall_or_beyond"] + mt2[1]["penetrations"],
                 hi["bed_pressure_noise"] > lo["bed_pressure_noise"]]
        unstable = results[0]["status"] == "unstable" and results[1]["status"] == "ok"
        claim = unstable or sum(worse) >= 2
        c = [_crit("paper's claim: n1=12,n2=4 worse in >= 2 of disorder, penetration, pressure noise "
                   "(or unstable)", f"{sum(worse)}/3 worse" + (", 12/4 unstable" if unstable else ""),
                   ">= 2/3", claim, "{}"),
             _crit("n1=4,n2=2 finite", mt2[1]["finite"], "True", mt2[1]["finite"], "{}"),
             _crit("n1=4,n2=2 |M/M0 - 1|", mt2[1]["mass_rel_error"], f"<= {MASS_BOUND:g}",
                   mt2[1]["mass_rel_error"] <= MASS_BOUND, "{:.1e}")]
        row["note"] = (f"bed disorder std(y)/dx {hi['bed_disorder']:.3f} vs {lo['bed_disorder']:.3f}; "
                       f"near-wall/beyond {hi['near_wall_or_beyond']} vs {lo['near_wall_or_beyond']}; "
                       f"bed pressure noise {hi['bed_pressure_noise']:.4f} vs {lo['bed_pressure_noise']:.4f} rho0 g H")
    else:
        c = _generic(mt, energy=case.extra.get("energy", False))
        if r["status"] != "ok":
            c.append(_crit("run completed", r["status"], "ok", False, "{}"))
        if "surge_section" in case.extra:
            g = case.extra["grid"]
            tr = surge_return(Path(r["folder"]) / "run", case.extra["surge_section"], g["H"])
            row["metrics"]["surge_return_t"] = tr
            row["grid"] = g
            c.append(_crit("surge back at the left wall (2nd impact) at t [s]", tr, f"<= t_end {mt['t_end']:.3g}",
                           math.isfinite(tr) and tr <= mt["t_end"], "{:.3g}"))
        if case.extra.get("at_rest"):
            from sph.numerics import water_height
            u = math.sqrt(math.hypot(*scene.fluid.g) * water_height(scene))
            c.append(_crit("water at rest: max |v| / sqrt(g H)", mt["max_speed"] / u, f"<= {REST_BOUND:.0%}",
                           mt["max_speed"] <= REST_BOUND * u, "{:.2%}"))
        if case.extra.get("jet"):
            row["note"] = f"max fluid speed {mt['max_speed']:.2f} m/s (the gate jet ~15 m/s)"
        else:
            row["note"] = f"peak |rho/rho0-1| {mt['density_peak']:.1%} (any particle); " + diag
    return row | {"criteria": c, "verdict": "PASS" if all(x["pass"] for x in c) else "FAIL"}


# ----------------------------------------------------------------------------------------------
COLS = [("case", "case", "{}"), ("setup", "set-up", "{}"), ("checks", "criteria (value vs bound)", "{}"),
        ("verdict", "verdict", "{}"), ("note", "note", "{}")]


SWEEP_COLS = [("case", "case", "{}"), ("H", "H [m]", "{:g}"), ("aspect", "H/W", "{:g}"), ("L", "L [m]", "{:g}"),
              ("dx_mm", "dx [mm]", "{:g}"), ("ratio", "W/dx, H/dx", "{}"), ("t_end", "t_end [s]", "{:.3g}"),
              ("t_return", "2nd impact [s]", "{:.3g}"), ("p99", "density p99", "{:.2%}"),
              ("peak", "density peak", "{:.1%}"), ("pen", "penetrations", "{}"), ("mass", "mass error", "{:.1e}"),
              ("verdict", "verdict", "{}")]


def sweep_rows(rows: list[dict]) -> list[dict]:
    """The dam-break sweep's rows (cases with a grid), flat for SWEEP_COLS."""
    out = []
    for r in rows:
        g, m = r.get("grid"), r.get("metrics") or {}
        if not g:
            continue
        out.append({"case": r["case"], "H": g["H"], "aspect": g["aspect"], "L": g["L"], "dx_mm": g["dx"] * 1000,
                    "ratio": f"{g['W'] / g['dx']:.4g}, {g['H'] / g['dx']:.4g}", "t_end": m.get("t_end"),
                    "t_return": m.get("surge_return_t"), "p99": m.get("density_p99_max"),
                    "peak": m.get("density_peak"), "pen": m.get("penetrations"), "mass": m.get("mass_rel_error"),
                    "verdict": r["verdict"]})
    return out


def _checks(row: dict) -> str:
    parts = []
    for c in row.get("criteria", []):
        v = c["value"]
        try:
            vs = c["fmt"].format(v) if v is not None else "-"
        except (ValueError, TypeError):
            vs = str(v)
        parts.append(f"{c['criterion']}: {vs} ({c['bound']}) {'ok' if c['pass'] else 'FAIL'}")
    return "; ".join(parts)


def figures(out: Path, rows: list[dict]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = []
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    swept = False
    for r in rows:
        s = r.get("series")
        if not s:
            continue
        if r.get("grid"):
            # the sweep's runs in one colour and one legend entry (its own table has the rows)
            b.plot(s["t"], s["p99"], color="k", alpha=0.3, lw=0.6, label=None if swept else "dam-break sweep")
            swept = True
            continue
        if r["case"].startswith("hydrostatic"):
            a.plot(s["t"], np.array(s["E"]) - s["E"][0], label=r["case"])
        b.plot(s["t"], s["p99"], label=r["case"])
    a.axhline(ENERGY_BOUND, color="r", ls="--", lw=0.8, label="bound")
    a.set(xlabel="t [s]", ylabel="(E - E0) / (M g H)", title="hydrostatic tank: total energy (kinetic + potential + elastic)")
    b.axhline(DENSITY_BOUND, color="r", ls="--", lw=0.8, label="bound 3 %")
    b.set(xlabel="t [s]", ylabel="99th percentile |rho/rho0 - 1|", title="density deviation", yscale="log")
    a.legend(fontsize=7)
    b.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out / "stability_series.png", dpi=120)
    plt.close(fig)
    files.append("stability_series.png")
    rep = next((r for r in rows if r["case"].startswith("repulsive") and r.get("verdict") != "SKIP"), None)
    if rep:
        keys = ["bed_disorder", "near_wall_or_beyond", "bed_pressure_noise"]
        fig, axs = plt.subplots(1, 3, figsize=(11, 3.5))
        for ax, k in zip(axs, keys):
            vals = [rep["metrics"][n][k] for n in ("n1=12,n2=4", "n1=4,n2=2")]
            ax.bar(["n1=12, n2=4", "n1=4, n2=2"], vals, color=["C3", "C0"])
            ax.set_title(k.replace("_", " "))
        fig.suptitle("repulsive wall exponents (dam break, paper preset)")
        fig.tight_layout()
        fig.savefig(out / "wall_exponents.png", dpi=120)
        plt.close(fig)
        files.append("wall_exponents.png")
    return files


def run_suite(out: Path, cache: Path, quick: bool = False, scheduler=None, workers: int = 1,
              quiet: bool = False, only: str | None = None) -> dict:
    from scenes.provenance import atomic_folder, code_version, write_json
    cs = cases(quick, only=only)
    specs = [s for c in cs for s in c.specs]
    oc = run_all(specs, cache, scheduler=scheduler, workers=workers, quiet=quiet,
                 desc="stability quick" if quick else "stability")
    rows, i = [], 0
    for c in cs:
        res = oc.results[i:i + len(c.specs)]
        i += len(c.specs)
        rows.append(evaluate(c, res))
    for r in rows:
        r["checks"] = _checks(r)
    with atomic_folder(Path(out)) as tmp:
        with open(tmp / "stability.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["case", "setup", "criterion", "value", "bound", "pass", "verdict"])
            for r in rows:
                for c in r.get("criteria") or [{"criterion": "-", "value": "", "bound": "", "pass": ""}]:
                    w.writerow([r["case"], r["setup"], c["criterion"], c["value"], c["bound"], c["pass"], r["verdict"]])
        from .cost import markdown
        files = figures(tmp, rows)
        md = [f"# Stability suite{' (quick)' if quick else ''}", "", markdown(rows, COLS), "",
              "Criteria and bounds: docs/studies.md. Figures: " + ", ".join(files), ""]
        sw = sweep_rows(rows)
        if sw:
            md += ["## Dam-break sweep", "", markdown(sw, SWEEP_COLS), ""]
        (tmp / "stability.md").write_text("\n".join(md))
        summary = {"quick": quick, "code_version": code_version(), "computed_runs": oc.computed,
                   "rows": [{k: v for k, v in r.items() if k != "series"} for r in rows],
                   "runs": [{"label": r["label"], "folder": r["folder"]} for r in oc.results]}
        write_json(tmp / "stability.json", summary)
    summary["rows"] = rows
    return summary
