"""The comparison report of one SPH run and one VOF case of the same scene.

:func:`build` samples both with the same definitions (:mod:`compare.quantities`) on one time grid,
computes the discrepancies (:mod:`compare.metrics`), against the experiment too where the scene
carries reference data (:mod:`compare.experiments`), adds the part of the scene's kind
(``[report] kind``, :mod:`compare.postprocess`), and writes to ``out``:

- ``report.html`` (self-contained: figures inlined) and ``report.md`` (figures beside it);
- ``figures/*.png``: snapshots of both runs cropped to the water (matplotlib), free-surface overlays,
  section, front and probe time series;
- ``series.csv`` (every series on the common time grid), ``profiles.csv`` (depth profiles at the
  chosen times), ``discrepancies.csv`` and ``summary.json`` (every number of the report).
"""
from __future__ import annotations

import base64
import csv
import html
import json
import math
import time
from pathlib import Path

import numpy as np

from .experiments import DATASETS, reference_series
from .metrics import discrepancy, fs_agreement, max_abs, rmse
from .quantities import NAMES, UNITS
from .results import default_ds, open_run, profiles, sample


def common_grid(runs, interval: float | None = None) -> np.ndarray:
    """Uniform times from 0 to the earliest last output of the runs, at ``interval`` (default:
    the coarsest median output spacing among the runs)."""
    ends = [max(r.times) for r in runs]
    if interval is None:
        interval = max(float(np.median(np.diff(r.times))) for r in runs if len(r.times) > 1)
    n = int(math.floor(min(ends) / interval + 1e-6))
    return np.round(np.arange(n + 1) * interval, 10)


def build(sph_run, foam_run, out: Path, times=None, say=print, scene=None, stages=None) -> dict:
    """Write the report of ``sph_run`` against ``foam_run`` to ``out``; return the summary.
    ``scene``: the scene whose post-processing and default times apply (default: the SPH run's;
    the run cache shares a run between scenes that differ only in their ``[report]`` table).
    ``stages``: {stage: wall seconds} of what ran before (the runs), for the stage-time table,
    to which the sampling and the figures' times are added."""
    t0 = time.perf_counter()
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    a, b = open_run(sph_run), open_run(foam_run)
    scene = scene or a.scene
    ds = default_ds(a, b)
    grid = common_grid([a, b])
    from .runs import default_times
    times = [t for t in (times or default_times(scene)) if t <= grid[-1] + 1e-9]
    sa, sb = sample(a, ds=ds), sample(b, ds=ds)
    ref = reference_series(scene)

    rows = []
    for key in sa:
        if key not in sb or sa[key].quantity in ("phi", "v"):
            continue
        d = discrepancy(sa[key], sb[key], t=grid)
        rows.append({"location": sa[key].location, "quantity": sa[key].quantity, "test": "SPH",
                     "reference": "VOF", **d})
    for key, r in ref.items():
        for s, label in ((sa, "SPH"), (sb, "VOF")):
            if key not in s:
                continue
            tr = r.t[(r.t >= 0) & (r.t <= grid[-1] + 1e-9)]
            d = discrepancy(s[key], r, t=tr)
            d["lag_s"], d["corr"] = float("nan"), float("nan")   # experiment times are not uniform
            rows.append({"location": r.location, "quantity": r.quantity, "test": label,
                         "reference": DATASETS[scene.reference.dataset], **d})

    pa, pb = profiles(a, times, ds=ds), profiles(b, times, xs=None, ds=ds)
    xs = pa["x"]
    pb = profiles(b, times, xs=xs, ds=ds)
    fs = []
    for t in times:
        if t in pa and t in pb:
            fs.append({"t": t, "agreement_percent": fs_agreement(xs, pa[t], pb[t]),
                       "rmse_m": rmse(pa[t], pb[t]), "max_abs_m": max_abs(pa[t], pb[t])})
    t_sampled = time.perf_counter()
    say(f"sampled both ({len(grid)} common times, ds = {ds * 1000:g} mm) in {t_sampled - t0:.1f} s")

    figs = {}
    figs["snapshots"] = _snapshots(a, b, times, out / "figures", scene)
    figs["free_surface"] = _free_surface(xs, pa, pb, fs, out / "figures" / "free_surface.png", scene)
    figs["series"] = _series_figures(sa, sb, ref, grid, scene, out / "figures")
    from . import sensors as sensing
    rec_a, rec_b = sensing.run_records(a), sensing.run_records(b)
    sensor_rows = sensing.sensor_rows(rec_a, rec_b, scene)
    if sensing.sensor_figure(rec_a, rec_b, scene, out / "figures" / "sensors.png", sensor_rows) is not None:
        figs["sensors"] = ["figures/sensors.png"]
    section = _kind_section(scene, a, b, sa, sb, ref, out / "figures", say)
    if section is not None:
        figs[section.key] = [f"figures/{f}" for f in section.figures]

    _write_series(out / "series.csv", grid, sa, sb)
    _write_profiles(out / "profiles.csv", xs, pa, pb, times)
    _write_table(out / "discrepancies.csv", rows)
    summary = {
        "scene": {"name": scene.name, "preset": scene.preset, "description": scene.description,
                  "reference": DATASETS.get(scene.reference.dataset) if scene.reference else None,
                  "end_time": scene.numerics.end_time},
        "effects": {"SPH": a.effects(), "VOF": b.effects()},
        "costs": [a.cost(), b.cost()],
        "sampling": {"ds_m": ds, "grid": {"t0": float(grid[0]), "t1": float(grid[-1]), "n": int(len(grid)),
                                         "dt": float(grid[1] - grid[0]) if len(grid) > 1 else None},
                     "times": list(times)},
        "free_surface": fs,
        "discrepancies": rows,
        "sensors": sensor_rows,
        "post_processing": {"kind": scene.report.kind, "key": section.key if section else None,
                            "tables": [list(t) for t in section.tables] if section else []},
        **({section.key: section.data} if section else {}),
        "figures": figs,
        "report_seconds": None,
        "stages": None,
    }
    summary["report_seconds"] = round(time.perf_counter() - t0, 2)
    summary["stages"] = {**(stages or {}), "sampling both runs": round(t_sampled - t0, 2),
                         "figures, tables and files": round(time.perf_counter() - t_sampled, 2)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=_json))
    (out / "report.md").write_text(_markdown(summary, section))
    (out / "report.html").write_text(_html(summary, out, section))
    return summary


def _kind_section(scene, a, b, sa, sb, ref, figures: Path, say):
    """The scene kind's part of the report (compare.postprocess), or None; a kind whose needs
    the scene does not meet is skipped with one line."""
    from . import postprocess
    post, why = postprocess.usable(scene)
    if why:
        say(why)
    if post is None or post.compare is None:
        return None
    return post.compare(scene, a, b, sa, sb, ref, figures)


def _json(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


# ----------------------------------------------------------------------------------------------
# data files
# ----------------------------------------------------------------------------------------------
def _write_series(path, grid, sa, sb):
    keys = [k for k in sa if k in sb]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s"] + [f"{src}:{k}" for k in keys for src in ("SPH", "VOF")])
        cols = [s[k].at(grid) for k in keys for s in (sa, sb)]
        for i, t in enumerate(grid):
            w.writerow([f"{t:.6g}"] + [f"{c[i]:.6g}" for c in cols])


def _write_profiles(path, xs, pa, pb, times):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["x_m"] + [f"{src}:d(t={t:g})" for t in times for src in ("SPH", "VOF")])
        for i, x in enumerate(xs):
            w.writerow([f"{x:.6g}"] + [f"{p[t][i]:.6g}" if t in p else "" for t in times for p in (pa, pb)])


def _write_table(path, rows):
    cols = ["location", "quantity", "test", "reference", "rmse", "rel_l2", "max_abs", "lag_s", "corr", "n", "units"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([f"{r[c]:.6g}" if isinstance(r[c], float) else r[c] for c in cols])


# ----------------------------------------------------------------------------------------------
# figures
# ----------------------------------------------------------------------------------------------
def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


WATER_BOX_SHARE = 0.999     # of each frame's water volume inside the view of the snapshots


def _weighted_range(v, w, share: float) -> tuple[float, float]:
    """The narrowest [lo, hi] of values ``v`` with weights ``w`` that leaves out at most
    (1 - share) / 2 of the weight on each side."""
    order = np.argsort(v)
    v, c = v[order], np.cumsum(w[order])
    cut = 0.5 * (1.0 - share) * c[-1]
    lo = v[min(np.searchsorted(c, cut, side="right"), v.size - 1)]
    hi = v[min(np.searchsorted(c, c[-1] - cut, side="left"), v.size - 1)]
    return float(lo), float(hi)


def water_box(frames, scene, margin: float = 0.06, share: float = WATER_BOX_SHARE) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) [m]: the view of the snapshots, the union over ``frames`` of the box that
    holds ``share`` of each frame's water volume (SPH fluid particles by volume m/rho, VOF cells
    by alpha.water x area where alpha >= 0.05), with a margin of ``margin`` of its extent on each
    axis, clipped to the domain. By volume, so that the thin spray a splash throws up the walls
    (VOF cells of alpha ~ 0.1 up to the top of the dam break's 1.6 m tank) does not set the
    view: it shows the water rather than the air above it."""
    (dx0, dy0), (dx1, dy1) = scene.geometry.domain.lower, scene.geometry.domain.upper
    boxes = []
    for fr in frames:
        if hasattr(fr, "alpha"):
            wet = fr.alpha >= 0.05
            x, y = fr.C[wet, 0], fr.C[wet, 1]
            w = fr.alpha[wet] * fr.hx[wet] * fr.hy[wet]
            half_x, half_y = fr.hx[wet] / 2, fr.hy[wet] / 2
        else:
            x, y = fr.x[fr.fluid], fr.y[fr.fluid]
            w = fr.V[fr.fluid] if hasattr(fr, "V") else np.ones_like(x)
            half_x = half_y = np.zeros_like(x)
        ok = np.isfinite(x) & np.isfinite(y) & (w > 0)
        if not ok.any():
            continue
        xl, xh = _weighted_range(x[ok], w[ok], share)
        yl, yh = _weighted_range(y[ok], w[ok], share)
        pad_x, pad_y = float(np.max(half_x[ok], initial=0.0)), float(np.max(half_y[ok], initial=0.0))
        boxes.append((xl - pad_x, xh + pad_x, yl - pad_y, yh + pad_y))
    if not boxes:
        return dx0, dx1, dy0, dy1
    b = np.array(boxes)
    x0, x1, y0, y1 = b[:, 0].min(), b[:, 1].max(), b[:, 2].min(), b[:, 3].max()
    px, py = margin * (x1 - x0), margin * (y1 - y0)
    return (max(dx0, x0 - px), min(dx1, x1 + px), max(dy0, y0 - py), min(dy1, y1 + py))


def draw_walls(ax, scene, color="0.25", lw=1.2) -> None:
    """The scene's walls as lines (arcs as polylines of 1/200 of the domain's width)."""
    from scenes import geometry as geo
    (x0, _), (x1, _) = scene.geometry.domain.lower, scene.geometry.domain.upper
    for wall in geo.all_walls(scene.geometry):
        pts = geo.path_polyline(wall, (x1 - x0) / 200)
        ax.plot(pts[:, 0], pts[:, 1], color=color, lw=lw)


def stacked(box) -> bool:
    """Panels of a view ``box`` wider than twice its height are stacked (a row of them would be
    thin strips); others sit side by side."""
    x0, x1, y0, y1 = box
    return (x1 - x0) > 2.0 * (y1 - y0)


def panel_grid(n: int, box, width: float = 11.0):
    """A figure of ``n`` panels of the view ``box`` at equal aspect, stacked or side by side
    (:func:`stacked`), with room for each panel's colour bar: (fig, axes, colour-bar orientation)."""
    plt = _plt()
    x0, x1, y0, y1 = box
    aspect = (y1 - y0) / (x1 - x0)
    if stacked(box):
        w = width * 0.86                                  # the rest: the vertical colour bars
        fig, axes = plt.subplots(n, 1, figsize=(width, n * (w * aspect + 0.55) + 0.4),
                                 layout="constrained", squeeze=False)
        return fig, list(axes[:, 0]), "vertical"
    w = 0.86 * width / n                                   # the rest: the axes' labels
    fig, axes = plt.subplots(1, n, figsize=(width, min(w * aspect, 9.0) + 1.2), layout="constrained",
                             squeeze=False)
    return fig, list(axes[0]), "horizontal"


def _marker_size(fig, ax, box, spacing: float) -> float:
    """Scatter marker area [pt^2] of a square ``spacing`` [m] wide in ``ax`` showing ``box``."""
    fig.canvas.draw()     # the constrained layout fixes the axes' size
    bb = ax.get_window_extent()
    pts_per_m = min(bb.width / (box[1] - box[0]), bb.height / (box[3] - box[2])) * 72.0 / fig.dpi
    return max(0.5, (spacing * pts_per_m) ** 2)


def cell_collection(fr, values, cmap, clim, wet=None):
    """VOF cells as filled rectangles coloured by ``values`` (``wet``: the cells to draw)."""
    from matplotlib.collections import PolyCollection
    sel = np.ones(len(fr.C), bool) if wet is None else wet
    c, hx, hy = fr.C[sel], fr.hx[sel] / 2, fr.hy[sel] / 2
    verts = np.stack([np.column_stack([c[:, 0] + sx * hx, c[:, 1] + sy * hy])
                      for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))], axis=1)
    pc = PolyCollection(verts, array=np.asarray(values)[sel], cmap=cmap, edgecolors="face", linewidths=0.2)
    pc.set_clim(*clim)
    return pc


SNAPSHOT_SHARE = 0.995      # of each run's water volume in a snapshot's view


def _snapshots(a, b, times, folder: Path, scene) -> list[str]:
    """SPH particles coloured by speed | VOF alpha.water | VOF speed (where alpha >= 1/2), one
    figure per time. The view at each time is the box that holds 99.5 % of each run's water
    volume then (:func:`water_box`, :data:`SNAPSHOT_SHARE`), so that the collapse early on is
    not a strip at the bottom of a tall tank and spray does not set the view; the three panels
    are stacked for a wide view and side by side otherwise (:func:`stacked`), each with its own
    colour bar.
    matplotlib with its constrained layout, which keeps a colour bar's label clear of its tick
    labels and the panels of its titles, and renders without an OpenGL context."""
    plt = _plt()
    frames = {}
    for t in times:
        try:
            frames[t] = (a.frame(t), b.frame(t))
        except KeyError:
            continue
    if not frames:
        return []
    spacing = float(a.meta["numerics"]["dx"])
    files = []
    for t, (fa, fb) in frames.items():
        box = water_box((fa, fb), scene, share=SNAPSHOT_SHARE)
        xa, ya, spa = fa.fluid_speed()
        spb = fb.speed()
        wet = fb.alpha >= 0.5
        vmax = float(max(np.nanmax(spa) if len(spa) else 0, np.nanmax(spb[wet]) if wet.any() else 0, 1e-6))
        fig, axes, orient = panel_grid(3, box)
        size = _marker_size(fig, axes[0], box, spacing)
        walls = fa.kind != 0
        panels = [("SPH: particles", "speed [m/s]"), ("VOF: alpha.water", "alpha.water"),
                  ("VOF: cells with alpha.water >= 1/2", "speed [m/s]")]
        for ax, (title, label) in zip(axes, panels):
            if title.startswith("SPH"):
                ax.scatter(fa.x[walls], fa.y[walls], s=size * 0.3, c="0.6", marker="s", linewidths=0)
                m = ax.scatter(xa, ya, c=spa, s=size, marker="s", cmap="viridis", vmin=0, vmax=vmax,
                               linewidths=0, rasterized=True)
            elif label == "alpha.water":
                m = ax.add_collection(cell_collection(fb, fb.alpha, "Blues", (0, 1), fb.alpha >= 0.01))
            else:
                m = ax.add_collection(cell_collection(fb, spb, "viridis", (0, vmax), wet))
            draw_walls(ax, scene)
            ax.set(xlim=box[:2], ylim=box[2:], aspect="equal")
            ax.set_title(f"{title}, t = {t:g} s", fontsize=9)
            ax.tick_params(labelsize=7)
            ax.set_ylabel("y [m]", fontsize=8)
            ax.set_xlabel("x [m]", fontsize=8)
            cb = fig.colorbar(m, ax=ax, orientation=orient, label=label,
                              **({"shrink": 0.9, "pad": 0.01} if orient == "vertical" else {"shrink": 0.8}))
            cb.ax.tick_params(labelsize=7)
            cb.set_label(label, fontsize=8)
        name = f"snapshot_t{t:g}.png"
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        files.append(f"figures/{name}")
    return files


def _free_surface(xs, pa, pb, fs, path: Path, scene) -> list[str]:
    plt = _plt()
    ts = [r["t"] for r in fs]
    fig, axes = plt.subplots(len(ts), 1, figsize=(8, 2.2 * max(len(ts), 1)), sharex=True, squeeze=False)
    from .quantities import bed_elevation
    zb = bed_elevation(scene, xs)
    for ax, r in zip(axes[:, 0], fs):
        t = r["t"]
        ax.fill_between(xs, zb, zb + np.minimum(pa[t], pb[t]), color="#cde", lw=0)
        ax.plot(xs, zb + pa[t], "-", color="C0", label="SPH")
        ax.plot(xs, zb + pb[t], "--", color="C1", label="VOF")
        ax.set_ylabel("eta [m]")
        ax.set_title(f"t = {t:g} s: agreement S = {r['agreement_percent']:.1f} %, RMSE {r['rmse_m'] * 1000:.1f} mm",
                     fontsize=9)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel("x [m]")
    fig.suptitle(f"{scene.name}: free-surface elevation eta = z_b + int phi dy", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [f"figures/{path.name}"]


def _series_figures(sa, sb, ref, grid, scene, folder: Path) -> list[str]:
    plt = _plt()
    files = []
    locs = []
    for k, s in sa.items():
        if k in sb and s.location not in locs:
            locs.append(s.location)
    for loc in locs:
        qs = [s.quantity for k, s in sa.items() if s.location == loc and k in sb and s.quantity not in ("phi", "v")]
        fig, axes = plt.subplots(1, len(qs), figsize=(3.6 * len(qs), 3.0), squeeze=False)
        for ax, q in zip(axes[0], qs):
            key = f"{loc}:{q}"
            ax.plot(sa[key].t, sa[key].values, "-", label="SPH")
            ax.plot(sb[key].t, sb[key].values, "--", label="VOF")
            if key in ref:
                r = ref[key]
                sel = r.t <= grid[-1] + 1e-9
                ax.plot(r.t[sel], r.values[sel], "ko", mfc="none", ms=4, label="experiment")
            ax.set(xlabel="t [s]", ylabel=f"{q} [{UNITS.get(q, '')}]", title=NAMES.get(q, q))
            ax.legend(fontsize=7)
        fig.suptitle(f"{scene.name}: {loc}", fontsize=10)
        fig.tight_layout()
        name = f"series_{_safe(loc)}.png"
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        files.append(f"figures/{name}")
    return files


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


# ----------------------------------------------------------------------------------------------
# Markdown and HTML
# ----------------------------------------------------------------------------------------------
def shown(value, spec: str, why: str = "") -> str:
    """``value`` formatted by ``spec`` for a printed summary, or "n/a" (with ``why`` in
    brackets) where it is missing or not finite: a summary never prints "nan"."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return f"n/a ({why})" if why else "n/a"
    return format(value, spec)


def _fmt(v, digits=4):
    if v is None:
        return "-"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "-"
        return f"{v:.{digits}g}"
    return str(v)


def _tables(s: dict, section=None) -> list[tuple[str, list[str], list[list[str]]]]:
    """(title, header, rows) of every table of the report, shared by Markdown and HTML; the
    scene kind's tables (``section``) last."""
    sc = s["scene"]
    t = []
    t.append(("Scene", ["", ""], [["name", sc["name"]], ["preset", sc["preset"] or "-"],
                                   ["description", sc["description"]], ["end time", f"{sc['end_time']:g} s"],
                                   ["reference data", sc["reference"] or "none"]]))
    eff = [[solver, e["name"], e["equation"], e["reference"]] for solver, es in s["effects"].items() for e in es]
    t.append(("Effects each solver used", ["solver", "effect", "equation", "reference"], eff))
    cost = [[c["solver"], c["resolution"], c["elements"], _fmt(c["steps"]), _fmt(c["wall_seconds"], 3),
             c["status"], _fmt(c["t_end"], 4)] for c in s["costs"]]
    t.append(("Run costs", ["solver", "resolution", "particles / cells", "steps", "wall time [s]", "status",
                            "t end [s]"], cost))
    fs = [[f"{r['t']:g}", f"{r['agreement_percent']:.1f}", f"{r['rmse_m'] * 1000:.2f}", f"{r['max_abs_m'] * 1000:.2f}"]
          for r in s["free_surface"]]
    t.append(("Free surface, SPH vs VOF: agreement S = 100 % x int min(d_SPH, d_VOF) dx / int max(d_SPH, d_VOF) dx",
              ["t [s]", "S [%]", "RMSE of d [mm]", "max |d_SPH - d_VOF| [mm]"], fs))
    rows = [[r["location"], r["quantity"], r["test"], r["reference"], _fmt(r["rmse"]), _fmt(r["rel_l2"], 3),
             _fmt(r["max_abs"]), _fmt(r["lag_s"], 3), _fmt(r["corr"], 3), str(r["n"]), r["units"]]
            for r in s["discrepancies"]]
    t.append(("Discrepancies (test against reference; lag > 0: the test lags)",
              ["location", "quantity", "test", "reference", "RMSE", "rel. L2", "max abs", "lag [s]", "corr",
               "n", "units"], rows))
    if s.get("sensors"):
        kpa = lambda v: _fmt(v / 1e3, 4)   # noqa: E731
        sens = [[r["sensor"], f"{r['rate_a'] / 1e3:.3g} / {r['rate_b'] / 1e3:.3g}",
                 kpa(r["a"]["peak"]), kpa(r["b"]["peak"]), _fmt(r["peak_ratio"], 3),
                 _fmt(r["a"]["t_peak"], 4), _fmt(r["b"]["t_peak"], 4),
                 _fmt(r["a"]["rise_time"] * 1e3, 3), _fmt(r["b"]["rise_time"] * 1e3, 3),
                 _fmt(r["a"]["impulse"], 4), _fmt(r["b"]["impulse"], 4), _fmt(r["impulse_ratio"], 3)]
                for r in s["sensors"]]
        t.append(("Wall sensors (compare.sensors: the mean over each face; the event is where p >= 10 % "
                  "of its peak; impulse = int p dt over it)",
                  ["sensor", "rate SPH / VOF [kHz]", "peak SPH [kPa]", "peak VOF [kPa]", "peak ratio",
                   "t peak SPH [s]", "t peak VOF [s]", "rise SPH [ms]", "rise VOF [ms]",
                   "impulse SPH [Pa s]", "impulse VOF [Pa s]", "impulse ratio"], sens))
    if s.get("stages"):
        t.append(("Stage times of this comparison (wall clock)", ["stage", "wall time [s]"],
                  [[name, _fmt(sec, 3)] for name, sec in s["stages"].items()]))
    if section is not None:
        t.extend(section.tables)
    return t


def tables(summary: dict) -> list[tuple[str, list[str], list[list[str]]]]:
    """(title, header, rows) of every table of a report from its summary (as :func:`build`
    returns it and summary.json holds it), the scene kind's last: what the report shows, for
    other pages to show too (the validation gallery)."""
    return _tables(summary) + [tuple(t) for t in summary.get("post_processing", {}).get("tables", [])]


def _md_table(header, rows):
    esc = lambda v: str(v).replace("|", "\\|")
    out = ["| " + " | ".join(esc(h) for h in header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(esc(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


def _intro(s):
    sm = s["sampling"]
    return (f"SPH and VOF sampled with one set of definitions (docs/compare.md) at sample spacing "
            f"ds = {sm['ds_m'] * 1000:g} mm, on the common time grid {sm['grid']['t0']:g}-{sm['grid']['t1']:g} s "
            f"({sm['grid']['n']} times). Free-surface overlays at t = {', '.join(f'{t:g}' for t in sm['times'])} s.")


def _markdown(s: dict, section=None) -> str:
    lines = [f"# sphvof compare: {s['scene']['name']}", "", _intro(s), ""]
    tables = _tables(s, section)
    for title, header, rows in tables[:3]:
        lines += [f"## {title}", "", _md_table(header, rows), ""]
    lines += ["## Snapshots", ""] + [f"![snapshot]({f})" for f in s["figures"]["snapshots"]] + [""]
    lines += ["## Free surface", "", _md_table(tables[3][1], tables[3][2]), ""]
    lines += [f"![free surface]({f})" for f in s["figures"]["free_surface"]] + [""]
    lines += ["## Time series", ""] + [f"![series]({f})" for f in s["figures"]["series"]] + [""]
    if s["figures"].get("sensors"):
        lines += ["## Wall sensors", ""] + [f"![sensors]({f})" for f in s["figures"]["sensors"]] + [""]
    if section is not None and section.figures:
        if section.heading:
            lines += [f"## {section.heading}", ""]
        lines += [f"![{section.alt or section.key}]({f})" for f in s["figures"][section.key]] + [""]
    for title, header, rows in tables[4:]:
        lines += [f"## {title}", "", _md_table(header, rows), ""]
    lines += ["Data: series.csv, profiles.csv, discrepancies.csv, summary.json.", ""]
    return "\n".join(lines)


CSS = """body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222;background:#fff}
table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #bbb;padding:3px 8px;font-size:13px}
th{background:#e8eef4}img{max-width:100%;border:1px solid #ddd;margin:4px 0}h1{color:#124}h2{color:#235}"""


def _html(s: dict, out: Path, section=None) -> str:
    def img(rel):
        data = base64.b64encode((out / rel).read_bytes()).decode()
        return f'<img alt="{html.escape(rel)}" src="data:image/png;base64,{data}">'

    def table(header, rows):
        h = "".join(f"<th>{html.escape(str(x))}</th>" for x in header)
        b = "".join("<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in r) + "</tr>" for r in rows)
        return f"<table><tr>{h}</tr>{b}</table>"

    tables = _tables(s, section)
    parts = [f"<h1>sphvof compare: {html.escape(s['scene']['name'])}</h1>", f"<p>{html.escape(_intro(s))}</p>"]
    for title, header, rows in tables[:3]:
        parts += [f"<h2>{html.escape(title)}</h2>", table(header, rows)]
    parts += ["<h2>Snapshots</h2>"] + [img(f) for f in s["figures"]["snapshots"]]
    parts += ["<h2>Free surface</h2>", table(tables[3][1], tables[3][2])] + [img(f) for f in s["figures"]["free_surface"]]
    parts += ["<h2>Time series</h2>"] + [img(f) for f in s["figures"]["series"]]
    if s["figures"].get("sensors"):
        parts += ["<h2>Wall sensors</h2>"] + [img(f) for f in s["figures"]["sensors"]]
    if section is not None and section.figures:
        if section.heading:
            parts += [f"<h2>{html.escape(section.heading)}</h2>"]
        parts += [img(f) for f in s["figures"][section.key]]
    for title, header, rows in tables[4:]:
        parts += [f"<h2>{html.escape(title)}</h2>", table(header, rows)]
    parts += ["<p>Data: series.csv, profiles.csv, discrepancies.csv, summary.json (beside this page).</p>"]
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>sphvof compare: "
            f"{html.escape(s['scene']['name'])}</title><style>{CSS}</style></head><body>"
            + "\n".join(parts) + "</body></html>\n")
