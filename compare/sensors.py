"""Wall pressure sensors: both solvers' records and the impact metrics, defined once.

A sensor (``[[outputs.sensors]]``, :class:`scenes.model.Sensor`) is a face of ``diameter`` on a
wall's surface. Its record is the mean gauge pressure over that face as each solver writes it:

- SPH (``sensors.csv`` of the run folder, at the sensor's ``rate``, sampled inside the compiled
  time loop): at points spaced along the face (:func:`scenes.geometry.sensor_face`), the
  Shepard-normalised pressure of the fluid particles within a kernel support,
  sum_j p_j V_j W / sum_j V_j W (fluid only: the wall particles' pressure is the boundary
  condition's, not the water's), averaged over the points;
- VOF (``postProcessing/sensors/<time>/p``, the ``patchProbes`` function object, every time
  step): the wall-face value of ``p`` nearest each of the same points, averaged over them, so
  that each face counts with the length of the sensor face it covers.

Impact metrics of a record p(t) (:func:`impact_metrics`):

- peak p_max and its time t_peak;
- the event: from the start of the interval around the peak where p >= EVENT_SHARE p_max to
  its end, or to the start plus a given ``window``;
- rise time: from the last crossing of 10 % of p_max to the first of 90 % before the peak;
- impulse: int p dt over the event (trapezoidal rule on the record's own times) [Pa s].

Between two solvers (:func:`sensor_rows`) both impulses are taken over the reference's (VOF's)
event duration from each record's own start: a record that rings about zero after its peak
(SPH's acoustic noise) would otherwise end its event at the first dip, and its impulse would
measure the noise, not the load.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

EVENT_SHARE = 0.1
RISE_FROM, RISE_TO = 0.1, 0.9


@dataclass(frozen=True)
class SensorRecord:
    """One sensor's pressure history from one run."""
    name: str
    source: str            # which solver and run
    t: np.ndarray          # [s]
    p: np.ndarray          # gauge pressure [Pa]

    @property
    def rate(self) -> float:
        """The record's mean sampling rate [Hz]."""
        return (len(self.t) - 1) / float(self.t[-1] - self.t[0]) if len(self.t) > 1 and self.t[-1] > self.t[0] else 0.0


def read_sph_sensors(folder: Path) -> dict[str, SensorRecord]:
    """The records of an SPH run folder's ``sensors.csv`` (columns t, sensor, p); {} without one."""
    path = Path(folder) / "sensors.csv"
    if not path.exists():
        return {}
    rows: dict[str, list[tuple[float, float]]] = {}
    with open(path) as fh:
        for r in csv.DictReader(fh):
            rows.setdefault(r["sensor"], []).append((float(r["t"]), float(r["p"])))
    out = {}
    for name, tp in rows.items():
        a = np.array(tp)
        out[name] = SensorRecord(name, f"SPH {Path(folder).name}", a[:, 0], a[:, 1])
    return out


def impact_metrics(t: np.ndarray, p: np.ndarray, window: float | None = None) -> dict[str, float]:
    """Peak, time of peak, rise time, the event's start and end and its impulse (module doc;
    ``window``: the event's duration [s], else until p falls below EVENT_SHARE of the peak).
    NaN for a record that never rises above zero."""
    t = np.asarray(t, float)
    p = np.asarray(p, float)
    nan = {k: math.nan for k in ("peak", "t_peak", "rise_time", "t_start", "t_end", "impulse")}
    if p.size == 0 or not np.isfinite(p).any() or np.nanmax(p) <= 0.0:
        return nan
    k = int(np.nanargmax(p))
    peak = float(p[k])
    above = p >= EVENT_SHARE * peak
    lo = k
    while lo > 0 and above[lo - 1]:
        lo -= 1
    hi = k
    while hi < p.size - 1 and above[hi + 1]:
        hi += 1
    t_end = float(t[hi])
    if window is not None and math.isfinite(window):
        t_end = min(float(t[lo]) + window, float(t[-1]))
        hi = int(np.searchsorted(t, t_end, side="right")) - 1
    sl = slice(lo, hi + 1)
    impulse = float(np.trapezoid(p[sl], t[sl])) if hi > lo else 0.0
    # rise: the last sample below 10 % before the peak, the first at or above 90 % after it
    before = p[: k + 1]
    low = np.nonzero(before < RISE_FROM * peak)[0]
    i10 = int(low[-1]) if low.size else 0
    i90 = i10 + int(np.argmax(before[i10:] >= RISE_TO * peak))
    return {"peak": peak, "t_peak": float(t[k]), "rise_time": float(t[i90] - t[i10]),
            "t_start": float(t[lo]), "t_end": t_end, "impulse": impulse}


def read_foam_sensors(case: Path, scene) -> dict[str, SensorRecord]:
    """The records of an interFoam case (:func:`foam_cases.reader.sensor_records`)."""
    from foam_cases.reader import sensor_records
    return {name: SensorRecord(name, f"VOF {Path(case).name}", t, p)
            for name, (t, p) in sensor_records(case, scene).items()}


def run_records(run) -> dict[str, SensorRecord]:
    """The sensor records of an opened run (:func:`compare.results.open_run`), either solver."""
    from .results import SPHRun
    return read_sph_sensors(run.path) if isinstance(run, SPHRun) else read_foam_sensors(run.path, run.scene)


def safe_ratio(a: float, b: float) -> float:
    """a / b, NaN where either is not finite or b is zero."""
    return a / b if b and math.isfinite(a) and math.isfinite(b) else math.nan


def sensor_rows(rec_a: dict[str, SensorRecord], rec_b: dict[str, SensorRecord], scene) -> list[dict]:
    """Per sensor of the scene: both records' impact metrics and the ratios a / b of the peaks
    and impulses (a: the test, SPH; b: the reference, VOF), both impulses over b's event
    duration (module doc), with each record's mean rate."""
    rows = []
    for s in scene.outputs.sensors:
        ra, rb = rec_a.get(s.name), rec_b.get(s.name)
        mb = impact_metrics(rb.t, rb.p) if rb is not None else impact_metrics([], [])
        window = mb["t_end"] - mb["t_start"]
        ma = impact_metrics(ra.t, ra.p, window) if ra is not None else impact_metrics([], [])
        rows.append({"sensor": s.name, "point": list(s.point), "diameter": s.diameter,
                     "rate_a": ra.rate if ra is not None else math.nan,
                     "rate_b": rb.rate if rb is not None else math.nan,
                     "window": window, "a": ma, "b": mb, "peak_ratio": safe_ratio(ma["peak"], mb["peak"]),
                     "impulse_ratio": safe_ratio(ma["impulse"], mb["impulse"])})
    return rows


def sensor_figure(rec_a: dict[str, SensorRecord], rec_b: dict[str, SensorRecord], scene, path: Path,
                  rows: list[dict], labels=("SPH", "VOF")) -> Path | None:
    """Each sensor's pressure history from both records at their own rates, one panel per
    sensor, the impact event of ``rows`` (:func:`sensor_rows` of the same records) shaded;
    None for a scene without sensors."""
    if not scene.outputs.sensors:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(scene.outputs.sensors)
    fig, axes = plt.subplots(n, 1, figsize=(8.0, 2.6 * n), squeeze=False, sharex=True)
    rows = {r["sensor"]: r for r in rows}
    for ax, s in zip(axes[:, 0], scene.outputs.sensors):
        for rec, label, style, which in ((rec_a, labels[0], "-", "a"), (rec_b, labels[1], "--", "b")):
            r = rec.get(s.name)
            if r is None:
                continue
            m = rows[s.name][which]
            ax.plot(r.t, r.p / 1e3, style, lw=0.8,
                    label=f"{label} ({r.rate / 1e3:.3g} kHz): peak {m['peak'] / 1e3:.3g} kPa at "
                          f"{m['t_peak']:.4g} s, impulse {m['impulse']:.3g} Pa s")
            if math.isfinite(m["t_start"]):
                ax.axvspan(m["t_start"], m["t_end"], color="C0" if style == "-" else "C1", alpha=0.08)
        ax.set(ylabel="p [kPa]", title=f"{s.name}: ({s.point[0]:g}, {s.point[1]:g}) m, "
                                         f"{s.diameter * 1e3:g} mm face")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
