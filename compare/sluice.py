"""The sluice gate's hydraulics from a run's section series, by one definition for both solvers.

Both solvers write ``sections.csv`` (t, section, x, depth, mean_u, max_u, q) every
``outputs.sample_interval`` with the definitions of :mod:`compare.quantities` (SPH: kernel
interpolation of the fluid fraction and velocity; VOF: alpha.water and U along the same lines).
From them, with the scene's sections (names ``x<position>``, see ``sluice_gate.toml``):

- head on the sill           H(t) = depth at x = 40 m (the reservoir; bed = sill = 26 m)
- vena contracta (jet)       y1 = depth, V1 = section-mean velocity at x = 65 m
- unit discharge             q = q at x = 65 m (the jet: q = V1 y1 there). In the quasi-steady
                             window the same water as through the gate, and the better reading:
                             the lip section x = 61 m cuts the plate's corner. SPH at dx = 0.25 m,
                             against the exact discharge from the reservoir's particle count
                             (25.06 m^2/s): x = 65 m +0.03 %, x = 61 m -1.2 %; VOF's two sections
                             agree within 0.6 %
- discharge coefficient      Cd = q / (a sqrt(2 g H))                 (a = gate opening)
- Froude number              Fr1 = V1 / sqrt(g y1)
- Belanger sequent depth     y2 = y1 / 2 (sqrt(1 + 8 Fr1^2) - 1)
- measured sequent depth     the largest window-mean depth downstream of the jet, on the apron
                             level (x = 105 or 125 m, depth over the sill level 26 m)

all as means over the quasi-steady window (default 3-8 s); and the accumulated volumes
Q(t) = int_0^t q dt (trapezoid) through the baffle (x = 20 m) and the gate (x = 61 m), whose
ratio is the paper's replenishment efficiency lambda = Q_baffle / Q_gate (Eq. 7); and, once a run
has reached its scene's end time beyond 12 s, the sequent depth over 12 s to that end.

The load on each radial gate, from the fields: the water's force per metre of width on the skin
plate, F = int (p_upstream - p_downstream) n ds, the pressure of each solver's own interpolation
half a spacing off each face (:func:`gate_force`), at every field output; against the closed
form at rest, Fx = rho0 g (H - y_lip)^2 / 2 for a level H below the plate's top
(:func:`hydrostatic_gate_force`).

The post-processing of the scenes of kind ``sluice`` (``[report] kind``, compare.postprocess): a
scene with a radial gate and the sections x40, x61 and x65 gets these numbers and figures after
``sphvof run`` (which also wants x20, the baffle) and in the comparison report.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from scenes import geometry as geo

from .quantities import bed_elevation
from .postprocess import PostProcessing, ReportSection, needs

# the paper's numbers (DIGEST.md section 3): (section, t [s], quantity, value)
PAPER_POINTS = [
    ("x61", 0.05, "mean_u", 0.9),
    ("x61", 5.0, "mean_u", 14.88),
    ("x65", 1.0, "mean_u", 7.39),
    ("x65", 1.0, "max_u", 7.67),
    ("x105", 7.0, "mean_u", 7.07),
    ("x105", 19.0, "mean_u", 1.4),
]
# Table 3: hole layout -> (inflow, gate outflow, lambda %)
PAPER_TABLE3 = {
    "bottom": (6148.7, 24136, 25.48), "middle": (5719.5, 29331, 19.50),
    "surface": (4679.9, 27347, 17.11), "bottom+middle": (5767.6, 27696, 20.82),
    "bottom+surface": (5272.9, 21850, 24.13), "middle+surface": (5640.5, 27369, 23.40),
    "all": (5235.8, 27459, 19.07),
}
# textbook range for this gate (../shared/data/sluice_radial_gate_case_H13_a3_R16.csv, and the issue)
CD_RANGE = (0.56, 0.68)
V1_RANGE = (14.1, 14.9)


def read_sections(run: Path) -> dict[str, dict[str, np.ndarray]]:
    """{section name: {t, depth, mean_u, max_u, q}} from a run's sections.csv."""
    rows: dict[str, dict[str, list]] = {}
    with open(Path(run) / "sections.csv") as fh:
        for r in csv.DictReader(fh):
            d = rows.setdefault(r["section"], {k: [] for k in ("t", "depth", "mean_u", "max_u", "q")})
            for k in d:
                d[k].append(float(r[k]))
    return {name: {k: np.asarray(v) for k, v in d.items()} for name, d in rows.items()}


def window_mean(sec: dict, key: str, t0: float, t1: float) -> float:
    sel = (sec["t"] >= t0 - 1e-9) & (sec["t"] <= t1 + 1e-9)
    return float(np.mean(sec[key][sel])) if sel.any() else math.nan


def value_at(sec: dict, key: str, t: float) -> float:
    return float(np.interp(t, sec["t"], sec[key])) if len(sec["t"]) else math.nan


def accumulated(sec: dict) -> np.ndarray:
    """Q(t) = int_0^t q dt [m^2] (trapezoid over the samples; q(0) = 0: the flow starts at rest)."""
    t = np.concatenate([[0.0], sec["t"]])
    q = np.concatenate([[0.0], sec["q"]])
    return np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(t))])[1:]


def belanger(y1: float, fr1: float) -> float:
    """Sequent depth of a hydraulic jump on a horizontal bed (Belanger 1828) [m]."""
    return 0.5 * y1 * (math.sqrt(1.0 + 8.0 * fr1 * fr1) - 1.0)


def jet_at_x65(sections: dict, g: float, t0: float, t1: float) -> tuple[float, float, float, float]:
    """The jet at x = 65 m over t0..t1: window-mean depth y1, velocity V1, Froude number Fr1 and
    Belanger's sequent depth y2 (NaN where the section is dry)."""
    y1 = window_mean(sections["x65"], "depth", t0, t1)
    V1 = window_mean(sections["x65"], "mean_u", t0, t1)
    Fr1 = V1 / math.sqrt(g * y1) if y1 > 0 else math.nan
    return y1, V1, Fr1, belanger(y1, Fr1) if y1 > 0 else math.nan


def held_inlet_level(scene) -> float | None:
    """The level an inlet opening of the scene holds [m] (an effect of the scene makes it hold
    one: foam_cases.effects), or None."""
    from foam_cases.effects import inlet_level
    from scenes.model import OpeningKind
    levels = [inlet_level(scene, op.name) for op in scene.geometry.openings if op.kind is OpeningKind.inlet]
    levels = [v for v in levels if v is not None]
    return levels[0] if levels else None


def jet_summary(sections: dict, scene, window=(3.0, 8.0)) -> dict:
    """The quasi-steady jet's hydraulics (module docstring), with the checks' verdicts."""
    g = abs(scene.fluid.g[1])
    gate = scene.geometry.radial_gates[0]
    a = gate.opening
    t0, t1 = window
    H = window_mean(sections["x40"], "depth", t0, t1)
    y1, V1, Fr1, y2 = jet_at_x65(sections, g, t0, t1)
    q = window_mean(sections["x65"], "q", t0, t1)
    q61 = window_mean(sections["x61"], "q", t0, t1)
    Cd = q / (a * math.sqrt(2 * g * H))
    out = {"window_s": list(window), "H_m": H, "y1_m": y1, "Cc": y1 / a, "V1_ms": V1, "q_m2s": q,
           "q_x61_m2s": q61, "Cd": Cd, "Fr1": Fr1, "y2_belanger_m": y2,
           "V1_ideal_ms": math.sqrt(2 * g * (H - y1)),
           "Cd_in_range": CD_RANGE[0] <= Cd <= CD_RANGE[1],
           "V1_in_range": V1_RANGE[0] <= V1 <= V1_RANGE[1]}
    return out


# the jump has settled by 12 s: its sequent depth is read from then to the end of the run
SEQUENT_FROM = 12.0


def sequent_window(scene) -> tuple[float, float] | None:
    """The sequent depth's window: 12 s to the scene's end time (None when it ends before 12 s)."""
    end = scene.numerics.end_time
    return (SEQUENT_FROM, end) if end > SEQUENT_FROM else None


def sequent_depth(sections: dict, scene, window: tuple[float, float] | None = None) -> dict:
    """The measured depth downstream of the jump (the largest window-mean depth over the sill
    level at x = 105 and 125 m) against Belanger's y2 from the same window's jet at x = 65 m
    (default window: :func:`sequent_window`)."""
    g = abs(scene.fluid.g[1])
    t0, t1 = window or sequent_window(scene)
    y1, V1, Fr1, y2_pred = jet_at_x65(sections, g, t0, t1)
    cands = {name: window_mean(sections[name], "depth", t0, t1) for name in ("x105", "x125") if name in sections}
    where = max(cands, key=cands.get)
    y2 = cands[where]
    return {"window_s": list(window), "y1_m": y1, "V1_ms": V1, "Fr1": Fr1, "y2_belanger_m": y2_pred,
            "y2_measured_m": y2, "measured_at": where, "deviation": y2 / y2_pred - 1.0,
            "within_10_percent": abs(y2 / y2_pred - 1.0) <= 0.10}


def replenishment(sections: dict) -> dict:
    """Accumulated volumes through the baffle and the gate, and lambda = Q_baffle / Q_gate."""
    qb = accumulated(sections["x20"])
    qg = accumulated(sections["x61"])
    return {"t_end_s": float(sections["x20"]["t"][-1]), "inflow_m2": float(qb[-1]),
            "gate_outflow_m2": float(qg[-1]),
            "lambda_percent": 100.0 * float(qb[-1]) / float(qg[-1]) if qg[-1] > 0 else math.nan}


def paper_points(sections: dict) -> list[dict]:
    out = []
    for name, t, key, ref in PAPER_POINTS:
        if name in sections and sections[name]["t"][-1] >= t - 1e-9:
            v = value_at(sections[name], key, t)
            out.append({"section": name, "t_s": t, "quantity": key, "paper": ref, "ours": v,
                        "difference": v - ref})
    return out


def initial_bottom_pressure(run: Path, scene) -> dict:
    """The reservoir's bottom pressure at t = 0 from the probe ``reservoir_bottom``, carried
    hydrostatically to the bed (rho g (y_probe - y_bed)), against rho g 13 m and the paper."""
    with open(Path(run) / "probes.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if r["probe"] == "reservoir_bottom"]
    first = rows[0]
    g = abs(scene.fluid.g[1])
    rho = scene.fluid.rho0
    # the bed under the probe and the initial level of the water region above it, from the
    # scene (13 m of water on the 26 m bed in the built-in scene), not restated here
    x = float(first["x"])
    y_bed = float(bed_elevation(scene, [x])[0])
    level = max(float(np.max(np.asarray(poly)[:, 1]))
                for poly in (geo.water_polygon(scene.geometry, w) for w in scene.geometry.water)
                if np.min(np.asarray(poly)[:, 0]) <= x <= np.max(np.asarray(poly)[:, 0]))
    lift = rho * g * (float(first["y"]) - y_bed)
    p_bed = float(first["p"]) + lift
    exact = rho * g * (level - y_bed)
    # summation density starts from positions alone (p = 0 at t = 0): its hydrostatic state is
    # the one the water settles into, read over 0.25-0.5 s (before the drawdown reaches x = 40 m)
    early = [float(r["p"]) for r in rows if 0.25 - 1e-9 <= float(r["t"]) <= 0.5 + 1e-9]
    settled = (sum(early) / len(early) + lift) if early else math.nan
    return {"t_s": float(first["t"]), "probe_p_Pa": float(first["p"]), "bed_p_Pa": p_bed,
            "exact_Pa": exact, "paper_Pa": 127.4e3, "deviation": p_bed / exact - 1.0,
            "bed_p_settled_0.25_0.5s_Pa": settled, "deviation_settled": settled / exact - 1.0}


# ----------------------------------------------------------------------------------------------
# figures (matplotlib, off screen)
# ----------------------------------------------------------------------------------------------
# ----------------------------------------------------------------------------------------------
# the load on the gate
# ----------------------------------------------------------------------------------------------
def _plate(gate, spacing: float):
    """Points on a radial gate's skin plate about ``spacing`` apart, the unit right-hand normals of
    its path (lip to top: they point downstream) and the arc length each point stands for [m]."""
    wall = geo.gate_wall(gate)
    pts, nrm = geo.sample_path(wall, spacing)
    return pts, nrm, np.full(len(pts), geo.path_length(wall) / max(len(pts), 1))


GATE_PROBE_STEPS = 6     # offsets tried off each face: offset, 2 offset, ... (a solver's solid plate)


def gate_force(frame, gate, spacing: float, offset: float, steps: int = GATE_PROBE_STEPS) -> dict:
    """The water's force on a radial gate's skin plate per metre of width [N/m]: the pressure of
    each solver's own interpolation (``frame.points``) off each face, integrated over both,

        F = sum_k (p_k(upstream face) - p_k(downstream face)) n_k ds_k,

    n the plate's downstream normal; ``Fx`` > 0 pushes the gate downstream. At each point of the
    plate the pressure is taken at the first of ``offset``, 2 ``offset``, ... ``steps`` ``offset``
    off the face that is water (phi >= 1/2): a solver's plate has a thickness of its own (the VOF
    mesher gives the thin plate whole cells, which have no field), so the nearest offset may lie
    in the solid; a face point with no water within reach (air above the level) has p = 0."""
    pts, nrm, ds = _plate(gate, spacing)
    out = {}
    for face, sign in (("upstream", -1.0), ("downstream", 1.0)):
        p = np.zeros(len(pts))
        found = np.zeros(len(pts), bool)
        for k in range(1, steps + 1):
            q = pts + sign * k * offset * nrm
            v = frame.points(q[:, 0], q[:, 1])
            wet = ~found & (v["phi"] >= 0.5) & np.isfinite(v["p"])
            p[wet] = v["p"][wet]
            found |= wet
        out[face] = p
    dp = out["upstream"] - out["downstream"]
    return {"Fx": float(np.sum(dp * nrm[:, 0] * ds)), "Fy": float(np.sum(dp * nrm[:, 1] * ds)),
            "Fx_upstream": float(np.sum(out["upstream"] * nrm[:, 0] * ds))}


def hydrostatic_gate_force(scene, gate) -> dict | None:
    """The closed form at t = 0: the water at rest upstream of the gate, level H (the top of the
    water region its skin plate bounds, ``cut_by``), pushes the plate's upstream face downstream
    with Fx = rho0 g int_{y_lip}^{min(H, top)} (H - y) dy [N/m] (the horizontal component of the
    pressure on a curved face is that on its vertical projection). None without such a region."""
    regions = [r for r in scene.geometry.water if gate.name in r.cut_by]
    if not regions:
        return None
    level = max(y for r in regions for _, y in r.polygon)
    rho_g = scene.fluid.rho0 * math.hypot(*scene.fluid.g)
    lo, hi = gate.lip[1], min(level, gate.top)
    if hi <= lo:
        return {"level_m": level, "Fx": 0.0}
    return {"level_m": level, "Fx": rho_g * ((level - lo) ** 2 - (level - hi) ** 2) / 2.0}


def gate_loads(run, times=None) -> dict:
    """Per radial gate: the force history at the run's field outputs (:func:`gate_force`, the
    pressure taken half a spacing off the plate: dx for SPH, the cell for VOF) and the closed
    form at t = 0. A VOF case writes no pressure at t = 0 (interFoam's p_rgh starts uniform), so
    its first field is the first output after it."""
    from .results import open_run
    run = open_run(run)
    scene = run.scene
    spacing = _spacing(run)
    times = [t for t in (run.times if times is None else times) if run.source == "SPH" or t > 0.0]
    out = {}
    for gate in scene.geometry.radial_gates:
        t_s, fx, fy = [], [], []
        for t in times:
            f = gate_force(run.frame(t), gate, spacing / 2.0, spacing / 2.0)
            t_s.append(float(t))
            fx.append(f["Fx"])
            fy.append(f["Fy"])
        ref = hydrostatic_gate_force(scene, gate)
        out[gate.name] = {"t": t_s, "Fx": fx, "Fy": fy,
                          "hydrostatic_Fx_t0": None if ref is None else ref["Fx"],
                          "level_m": None if ref is None else ref["level_m"]}
    return out


def gate_load_figure(loads: dict[str, dict], out: Path) -> Path | None:
    """The horizontal force on each gate against time, per solver, with the closed form at t = 0."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    gates = sorted({g for v in loads.values() for g in v})
    if not gates:
        return None
    fig, axes = plt.subplots(len(gates), 1, figsize=(8, 3.0 * len(gates)), squeeze=False, layout="constrained")
    for ax, g in zip(axes[:, 0], gates):
        ref = None
        for solver, by_gate in loads.items():
            d = by_gate.get(g)
            if d is None:
                continue
            ax.plot(d["t"], np.asarray(d["Fx"]) / 1e3, marker=".", label=solver)
            ref = d["hydrostatic_Fx_t0"] if d["hydrostatic_Fx_t0"] is not None else ref
        if ref is not None:
            ax.axhline(ref / 1e3, color="k", ls="--", lw=1.0, label="hydrostatic, t = 0")
        ax.set(xlabel="t [s]", ylabel="Fx [kN/m]", title=f"gate {g!r}: horizontal force per metre of width")
        ax.legend(fontsize=8)
    path = Path(out) / "gate_force.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def gate_load_rows(loads: dict[str, dict], window=(3.0, 8.0)) -> list[list[str]]:
    """Per gate and solver: the force at its first field against the closed form, and the mean
    over the quasi-steady window."""
    rows = []
    for solver, by_gate in loads.items():
        for g, d in by_gate.items():
            t, fx = np.asarray(d["t"]), np.asarray(d["Fx"])
            ref = d["hydrostatic_Fx_t0"]
            first = f"{fx[0] / 1e3:.1f} (t = {t[0]:g} s)" if len(t) else "-"
            vs = f"{fx[0] / ref - 1:+.1%}" if len(t) and ref and t[0] == 0.0 else "n/a (no field at t = 0)"
            inw = (t >= window[0]) & (t <= window[1])
            mean = f"{fx[inw].mean() / 1e3:.1f}" if inw.any() else "-"
            rows.append([g, solver, "-" if ref is None else f"{ref / 1e3:.1f}", first, vs, mean])
    return rows


GATE_LOAD_COLUMNS = ["gate", "solver", "hydrostatic Fx at t = 0 [kN/m]", "Fx at the first field [kN/m]",
                     "first field / hydrostatic - 1", "mean Fx, t = 3-8 s [kN/m]"]


PAPER_FIELD_TIMES = (0.0, 0.5, 4.0, 7.5, 12.5, 20.0)
VECTOR_TIMES = (7.5, 8.5)


def _fluid_points(run, t: float):
    """(x, y, u, v, p) of the fluid at output time t: SPH fluid particles, or VOF cells with
    alpha.water >= 1/2 (the same fluid/air split the section quantities use)."""
    fr = run.frame(t)
    if run.source == "SPH":
        fl = fr.fluid
        return fr.x[fl], fr.y[fl], fr.vx[fl], fr.vy[fl], fr.p[fl]
    wet = fr.alpha >= 0.5
    return fr.C[wet, 0], fr.C[wet, 1], fr.U[wet, 0], fr.U[wet, 1], fr.p[wet]


def _spacing(run) -> float:
    """Particle spacing or cell size [m] (marker sizes follow it)."""
    if run.source == "SPH":
        return float(run.meta["numerics"]["dx"])
    return float(run.info.get("hx", 0.25))


def _walls(ax, scene):
    from .report import draw_walls
    draw_walls(ax, scene)


def field_figures(run, out: Path, times=PAPER_FIELD_TIMES) -> list[Path]:
    """Speed and gauge pressure of the fluid at the paper's times (its Fig. 6), one PNG each:
    the times stacked, each panel the box of the water over those times
    (compare.report.water_box), one colour bar beside them."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .report import _marker_size, water_box
    out.mkdir(parents=True, exist_ok=True)
    times = [t for t in times if min(abs(t - s) for s in run.times) < 1e-6]
    if not times:
        return []
    scene = run.scene
    box = water_box([run.frame(t) for t in times], scene)
    aspect = (box[3] - box[2]) / (box[1] - box[0])
    files = []
    for qty, label, cmap, lim in (("speed", "speed [m/s]", "viridis", (0, 16)),
                                  ("pressure", "gauge pressure [kPa]", "coolwarm", (-20, 160))):
        fig, axes = plt.subplots(len(times), 1, figsize=(12, len(times) * (10.3 * aspect + 0.35) + 0.7),
                                 sharex=True, squeeze=False, layout="constrained")
        for ax in axes[:, 0]:
            ax.set(xlim=box[:2], ylim=box[2:], aspect="equal")
        size = _marker_size(fig, axes[0, 0], box, _spacing(run))
        for ax, t in zip(axes[:, 0], times):
            x, y, u, v, p = _fluid_points(run, t)
            val = np.hypot(u, v) if qty == "speed" else p / 1e3
            sc = ax.scatter(x, y, c=val, s=size, marker="s", cmap=cmap,
                            vmin=lim[0], vmax=lim[1],
                            linewidths=0, rasterized=True)
            _walls(ax, scene)
            ax.set(xlim=box[:2], ylim=box[2:], aspect="equal")
            ax.set_title(f"t = {t:g} s", fontsize=8, loc="left", pad=2)
            ax.set_ylabel("y [m]", fontsize=7)
            ax.tick_params(labelsize=7)
        axes[-1, 0].set_xlabel("x [m]")
        fig.colorbar(sc, ax=axes[:, 0], label=label, shrink=0.8, pad=0.01)
        fig.suptitle(f"{run.source}: {label.split(' [')[0]}", fontsize=10)
        path = out / f"{run.source.lower()}_{qty}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files


def model_figure(scene, out: Path) -> Path:
    """The model at t = 0 (the paper's Fig. 5): walls, the initial water and the scene's
    sections with their names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon
    out.mkdir(parents=True, exist_ok=True)
    (x0, y0), (x1, y1) = scene.geometry.domain.lower, scene.geometry.domain.upper
    fig, ax = plt.subplots(figsize=(12, 12 * (y1 - y0) / (x1 - x0) + 1.0), layout="constrained")
    for w in scene.geometry.water:
        ax.add_patch(Polygon(np.asarray(geo.water_polygon(scene.geometry, w)), closed=True,
                             facecolor="#9cc3e6", edgecolor="none"))
    _walls(ax, scene)
    for sec in scene.outputs.sections:
        ax.axvline(sec.x, color="C3", lw=0.7, ls="--")
        ax.text(sec.x, y1, f" {sec.x:g}", rotation=90, va="top", ha="right", fontsize=7, color="C3")
    ax.set(xlim=(x0, x1), ylim=(y0, y1), aspect="equal", xlabel="x [m]", ylabel="elevation [m]",
           title=f"{scene.name}: the model at t = 0, sections (dashed) at x [m]")
    path = out / "model.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def vector_figure(run, out: Path, times=VECTOR_TIMES, region=(55.0, 135.0)) -> Path | None:
    """Velocity vectors in the gate-basin region at 7.5 and 8.5 s (the paper's Fig. 7)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    times = [t for t in times if min(abs(t - s) for s in run.times) < 1e-6]
    if not times:
        return None
    fig, axes = plt.subplots(len(times), 1, figsize=(12, 2.6 * len(times)), squeeze=False, layout="constrained")
    for ax, t in zip(axes[:, 0], times):
        x, y, u, v, _ = _fluid_points(run, t)
        sel = (x >= region[0]) & (x <= region[1])
        # one vector per 1 m x 1 m bin (the mean of its fluid), so both solvers read alike
        bx = np.floor(x[sel]).astype(int)
        by = np.floor(y[sel]).astype(int)
        keys = bx * 1000 + by
        uniq, inv = np.unique(keys, return_inverse=True)
        cnt = np.bincount(inv)
        mx = np.bincount(inv, x[sel]) / cnt
        my = np.bincount(inv, y[sel]) / cnt
        mu = np.bincount(inv, u[sel]) / cnt
        mv = np.bincount(inv, v[sel]) / cnt
        q = ax.quiver(mx, my, mu, mv, np.hypot(mu, mv), cmap="viridis", scale=400, width=0.0015, clim=(0, 16))
        _walls(ax, run.scene)
        ax.set_xlim(*region)
        ax.set_ylim(run.scene.geometry.domain.lower[1], 40)
        ax.set_aspect("equal")
        ax.set_title(f"{run.source}: velocity at t = {t:g} s (1 m bins)", fontsize=9)
    fig.colorbar(q, ax=axes[:, 0], label="speed [m/s]", shrink=0.7)
    path = out / f"{run.source.lower()}_vectors.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def history_figures(series: dict[str, dict], out: Path) -> list[Path]:
    """Section-mean velocity histories at x = 61/65 m and at 85/105 m, each solver, with the
    paper's values as markers (its Figs. 8 and 9). ``series``: {solver label: read_sections(...)}."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out.mkdir(parents=True, exist_ok=True)
    files = []
    styles = {"SPH": "-", "VOF": "--"}
    for pair in (("x61", "x65"), ("x85", "x105")):
        fig, ax = plt.subplots(figsize=(8, 4))
        for label, sec in series.items():
            for name, color in zip(pair, ("C0", "C3")):
                if name in sec:
                    ax.plot(sec[name]["t"], sec[name]["mean_u"], styles.get(label, ":"), color=color,
                            lw=1.2, label=f"{label} {name[1:]} m")
        for name, t, key, val in PAPER_POINTS:
            if name in pair and key == "mean_u":
                ax.plot(t, val, "ko", ms=5, mfc="none")
        ax.plot([], [], "ko", mfc="none", label="paper")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("section-mean velocity [m/s]")
        ax.set_title(f"sections x = {pair[0][1:]} and {pair[1][1:]} m")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        path = out / f"history_{pair[0]}_{pair[1]}.png"
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files


# ----------------------------------------------------------------------------------------------
# one run's hydraulics report
# ----------------------------------------------------------------------------------------------
def analyse(run, sections: dict | None = None) -> dict:
    """Every check of the sluice issue that one run (a folder or an opened run) answers (module
    docstring); ``sections``: its read_sections, when the caller has them already."""
    from .results import open_run
    run = open_run(run)
    scene = run.scene
    sec = sections if sections is not None else read_sections(run.path)
    res = {"solver": run.source, "run": str(run.path), "jet": jet_summary(sec, scene),
           "paper_points": paper_points(sec),
           "layout": scene.geometry.baffles[0].layout.value if scene.geometry.baffles else None}
    if "x20" in sec:
        res["replenishment"] = replenishment(sec)
    if (run.path / "volumes.csv").exists():
        with open(run.path / "volumes.csv") as fh:
            last = list(csv.DictReader(fh))[-1]
        res["volumes_m2"] = {k: float(v) for k, v in last.items()}
    level = held_inlet_level(scene)
    if level is not None and "volumes_m2" in res and "x61" in sec:
        # an inlet that holds a level (the constant-head preset: no baffle): what came in
        # through it against what left through the gate (equal once the reservoir no longer
        # draws down)
        qg = float(accumulated(sec["x61"])[-1])
        vin = res["volumes_m2"].get("inflow", math.nan)
        res["constant_head"] = {"level_m": level, "t_end_s": float(sec["x61"]["t"][-1]),
                                "inflow_m2": vin, "gate_outflow_m2": qg,
                                "inflow_over_gate_percent": 100.0 * vin / qg if qg > 0 else math.nan}
    window = sequent_window(scene)
    if window is not None and sec["x65"]["t"][-1] >= window[1] - 1e-6:
        res["sequent_depth"] = sequent_depth(sec, scene, window)
    if (run.path / "probes.csv").exists():
        try:
            res["bottom_pressure_t0"] = initial_bottom_pressure(run.path, scene)
        except (KeyError, IndexError):
            pass
    if scene.geometry.radial_gates and run.times:
        res["gate_loads"] = gate_loads(run)
    lay = res["layout"]
    if lay in PAPER_TABLE3 and "replenishment" in res:
        res["replenishment"]["paper_lambda_percent"] = PAPER_TABLE3[lay][2]
    return res


def run_report(run_path: Path, say=print) -> dict:
    """Write ``hydraulics.json`` and ``figures/`` (fields, vectors, section histories) into a
    finished run folder, each through a temporary name; return the analysis."""
    import shutil
    import tempfile

    from scenes.provenance import write_json

    from .results import open_run
    run_path = Path(run_path)
    run = open_run(run_path)
    sec = read_sections(run_path)
    res = analyse(run, sec)
    tmp = Path(tempfile.mkdtemp(prefix=".figures.tmp-", dir=run_path))
    try:
        field_figures(run, tmp)
        vector_figure(run, tmp)
        history_figures({run.source: sec}, tmp)
        if "gate_loads" in res:
            gate_load_figure({run.source: res["gate_loads"]}, tmp)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    final = run_path / "figures"
    if final.exists():
        shutil.rmtree(final)
    tmp.rename(final)
    res["figures"] = sorted(str(p.relative_to(run_path)) for p in final.glob("*.png"))
    write_json(run_path / "hydraulics.json", res)
    from .report import shown as s_
    j = res["jet"]
    dry = "the section is dry in the window"
    say(f"jet (t = {j['window_s'][0]:g}-{j['window_s'][1]:g} s): H = {s_(j['H_m'], '.2f')} m, "
        f"y1 = {s_(j['y1_m'], '.2f', dry)} m (Cc {s_(j['Cc'], '.3f')}), V1 = {s_(j['V1_ms'], '.2f')} m/s, "
        f"q = {s_(j['q_m2s'], '.2f')} m^2/s, Cd = {s_(j['Cd'], '.3f')}, Fr1 = {s_(j['Fr1'], '.2f')}, "
        f"Belanger y2 = {s_(j['y2_belanger_m'], '.2f')} m")
    for g, d in res.get("gate_loads", {}).items():
        if d["t"] and d["hydrostatic_Fx_t0"]:
            say(f"gate {g!r}: Fx = {d['Fx'][0] / 1e3:.1f} kN/m at t = {d['t'][0]:g} s (hydrostatic at rest "
                f"{d['hydrostatic_Fx_t0'] / 1e3:.1f} kN/m), {d['Fx'][-1] / 1e3:.1f} kN/m at t = {d['t'][-1]:g} s")
    r = res.get("replenishment")
    if r is None:
        v = res.get("volumes_m2", {})
        none = "no volumes.csv"
        say(f"volumes at the end [m^2]: in the domain {s_(v.get('volume'), '.1f', none)}, "
            f"inflow {s_(v.get('inflow'), '.1f', none)}, outflow {s_(v.get('outflow'), '.1f', none)}")
        return res
    say(f"replenishment to t = {r['t_end_s']:g} s: baffle {r['inflow_m2']:.0f} m^2, gate {r['gate_outflow_m2']:.0f} m^2, "
        f"lambda = {s_(r['lambda_percent'], '.1f', 'nothing passed the gate')} %")
    return res


# ----------------------------------------------------------------------------------------------
# SPH against VOF
# ----------------------------------------------------------------------------------------------
def compare_runs(sph_path: Path, foam_path: Path, figures: Path, window=(3.0, 8.0)) -> dict:
    """Both runs' hydraulics side by side, the x = 65 m section-mean velocity check (SPH and VOF
    within 10 % in the quasi-steady window), and the histories of both in one figure each."""
    sa, sb = read_sections(sph_path), read_sections(foam_path)
    a, b = analyse(sph_path, sa), analyse(foam_path, sb)
    ua = window_mean(sa["x65"], "mean_u", *window)
    ub = window_mean(sb["x65"], "mean_u", *window)
    # the same check on the common time grid, sample by sample
    t = sa["x65"]["t"][(sa["x65"]["t"] >= window[0]) & (sa["x65"]["t"] <= window[1])]
    rel = np.abs(np.interp(t, sa["x65"]["t"], sa["x65"]["mean_u"]) / np.interp(t, sb["x65"]["t"], sb["x65"]["mean_u"]) - 1)
    paths = history_figures({"SPH": sa, "VOF": sb}, Path(figures))
    if "gate_loads" in a and "gate_loads" in b:
        gate_fig = gate_load_figure({"SPH": a["gate_loads"], "VOF": b["gate_loads"]}, Path(figures))
        paths += [gate_fig] if gate_fig is not None else []
    return {"SPH": a, "VOF": b, "x65_window_s": list(window), "x65_mean_u_SPH": ua, "x65_mean_u_VOF": ub,
            "x65_relative_difference": ua / ub - 1.0, "x65_max_sample_difference": float(rel.max()) if len(rel) else math.nan,
            "x65_within_10_percent": abs(ua / ub - 1.0) <= 0.10, "figure_paths": paths}


def report_tables(sl: dict) -> list[tuple[str, list[str], list[list[str]]]]:
    """Tables of the comparison report's sluice section."""
    f = lambda v, d=4: "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else (
        f"{v:.{d}g}" if isinstance(v, float) else str(v))
    rows = []
    keys = [("H_m", "head on the sill H [m]"), ("y1_m", "jet depth y1 at x = 65 m [m]"), ("Cc", "Cc = y1 / a"),
            ("V1_ms", "jet velocity V1 [m/s]"), ("q_m2s", "unit discharge q at x = 65 m [m^2/s]"),
            ("Cd", "Cd = q / (a sqrt(2 g H))"), ("Fr1", "Fr1"), ("y2_belanger_m", "Belanger y2 [m]")]
    for k, label in keys:
        rows.append([label, f(sl["SPH"]["jet"][k]), f(sl["VOF"]["jet"][k])])
    rows.append(["Cd in 0.56-0.68", str(sl["SPH"]["jet"]["Cd_in_range"]), str(sl["VOF"]["jet"]["Cd_in_range"])])
    rows.append(["V1 in 14.1-14.9 m/s", str(sl["SPH"]["jet"]["V1_in_range"]), str(sl["VOF"]["jet"]["V1_in_range"])])
    out = [(f"Sluice gate: quasi-steady jet, t = {sl['x65_window_s'][0]:g}-{sl['x65_window_s'][1]:g} s", ["", "SPH", "VOF"], rows)]
    out.append(("Sluice gate: section-mean velocity at x = 65 m, SPH vs VOF",
                ["SPH [m/s]", "VOF [m/s]", "SPH/VOF - 1", "largest sample difference", "within 10 %"],
                [[f(sl["x65_mean_u_SPH"]), f(sl["x65_mean_u_VOF"]), f"{sl['x65_relative_difference']:+.1%}",
                  f"{sl['x65_max_sample_difference']:.1%}", str(sl["x65_within_10_percent"])]]))
    pp = []
    for ra, rb in zip(sl["SPH"]["paper_points"], sl["VOF"]["paper_points"]):
        pp.append([ra["section"], f(ra["t_s"]), ra["quantity"], f(ra["paper"]), f(ra["ours"]), f(rb["ours"])])
    out.append(("Sluice gate: the paper's section values", ["section", "t [s]", "quantity", "paper", "SPH", "VOF"], pp))
    if all("replenishment" in sl[k] for k in ("SPH", "VOF")):
        rep = [[k, f(sl[k]["replenishment"]["inflow_m2"]), f(sl[k]["replenishment"]["gate_outflow_m2"]),
                f(sl[k]["replenishment"]["lambda_percent"]), f(sl[k]["replenishment"].get("paper_lambda_percent"))]
               for k in ("SPH", "VOF")]
        out.append(("Sluice gate: replenishment (Eq. 7)", ["solver", "through the baffle [m^2]", "through the gate [m^2]",
                                                            "lambda [%]", "paper lambda [%]"], rep))
    if all("gate_loads" in sl[k] for k in ("SPH", "VOF")):
        out.append(("Sluice gate: the water's force on the gate per metre of width (closed form: "
                    "rho0 g (H - y_lip)^2 / 2 on the upstream face at rest)", GATE_LOAD_COLUMNS,
                    gate_load_rows({k: sl[k]["gate_loads"] for k in ("SPH", "VOF")}, tuple(sl["x65_window_s"]))))
    if all("constant_head" in sl[k] for k in ("SPH", "VOF")):
        rep = [[k, f(sl[k]["constant_head"]["level_m"]), f(sl[k]["jet"]["H_m"]), f(sl[k]["constant_head"]["t_end_s"]),
                f(sl[k]["constant_head"]["inflow_m2"]), f(sl[k]["constant_head"]["gate_outflow_m2"]),
                f(sl[k]["constant_head"]["inflow_over_gate_percent"])] for k in ("SPH", "VOF")]
        out.append(("Sluice gate: constant-head inflow", ["solver", "held level [m]", "head on the sill H, jet window [m]",
                                                          "to t [s]", "through the inlet [m^2]", "through the gate [m^2]",
                                                          "inlet / gate [%]"], rep))
    return out


# ----------------------------------------------------------------------------------------------
# the post-processing of kind "sluice" (compare.postprocess)
# ----------------------------------------------------------------------------------------------
NEEDS = ("x40", "x61", "x65")             # the head on the sill, the lip, the jet
RUN_NEEDS = ("x20",) + NEEDS              # `sphvof run` also reads the baffle's replenishment


def _sections(names) -> str:
    names = list(names)
    return ", ".join(names[:-1]) + f" and {names[-1]}" if len(names) > 1 else names[0]


def missing(scene) -> str | None:
    """What a scene of this kind lacks for its post-processing, in one line (None: nothing)."""
    need = []
    if not scene.geometry.radial_gates:
        need.append("a radial gate (geometry.radial_gates)")
    have = {s.name for s in scene.outputs.sections}
    if not set(NEEDS) <= have:
        need.append(f"the sections {_sections(NEEDS)} of sluice_gate.toml")
    return needs(need)


def after_run(scene, run: Path, solver: str, say=print) -> dict | None:
    """``sphvof run``: hydraulics.json and figures/ in the run folder (:func:`run_report`)."""
    run = Path(run)
    if not (run / "sections.csv").exists():
        return None
    if not set(RUN_NEEDS) <= {s.name for s in scene.outputs.sections}:
        say(f"sluice report skipped: it needs the sections {_sections(RUN_NEEDS)} of sluice_gate.toml")
        return None
    return run_report(run, say=say)


def compare_section(scene, sph, vof, series_sph: dict, series_vof: dict, reference: dict, figures: Path):
    """The comparison report's sluice part (:func:`compare_runs`); None when a run wrote no
    sections.csv."""
    if not ((Path(sph.path) / "sections.csv").exists() and (Path(vof.path) / "sections.csv").exists()):
        return None
    sl = compare_runs(sph.path, vof.path, figures)
    names = [model_figure(scene, figures).name]
    for run in (sph, vof):
        names += [p.name for p in field_figures(run, figures)]
    for run in (sph, vof):
        v = vector_figure(run, figures)
        names += [v.name] if v is not None else []
    names += [p.name for p in sl.pop("figure_paths")]
    return ReportSection("sluice", sl, names, tables=report_tables(sl),
                         heading="Sluice gate: the paper's views (Figs. 5-9): the model, the fields at "
                                 "its times, the velocity vectors, the section histories")


POST_PROCESSING = PostProcessing(kind="sluice", missing=missing, after_run=after_run, compare=compare_section)
