"""Read interFoam results as numpy arrays (foamlib), or as VTK (foamToVTK / pyvista).

Definitions shared with the SPH side:

- front at time t = the largest x of cells with alpha.water >= 0.5 whose centre lies in the
  scene's ``outputs.fronts[0]`` band [y_min, y_max];
- height (wetted depth) at a section = the integral of alpha.water dy along x = section.x
  (cell values, so the integral is sum(alpha * row height)); the column height uses the
  section named ``column`` (else the first section).

Both come from the ``lines`` function object (written every ``outputs.sample_interval``) when it
exists, else from the field files at the output times.
"""
from __future__ import annotations

import json
import re
from functools import lru_cache
from pathlib import Path

import numpy as np

from . import v1912
from .dictionaries import band_rows, front_set_name, section_set_name
from .errors import FoamError


def is_time_name(name: str) -> bool:
    """Whether a case folder's entry is a time directory (its name a number: 0, 0.05, 1e-05)."""
    try:
        float(name)
        return True
    except ValueError:
        return False


def output_times(case: Path) -> list[float]:
    """Times with written fields (alpha.water present), ascending, 0 included."""
    case = Path(case)
    return sorted(float(p.name) for p in case.iterdir()
                  if p.is_dir() and is_time_name(p.name) and (p / "alpha.water").exists())


def _time_dir(case: Path, t: float) -> Path:
    for p in Path(case).iterdir():
        if p.is_dir() and is_time_name(p.name) and abs(float(p.name) - t) < 1e-9:
            return p
    raise FoamError(f"no time directory {t:g} in {case}; available: {output_times(case)}")


@lru_cache(maxsize=8)
def _mesh(case: str, stamp: float):
    from .mesh import read_mesh_boxes
    centres, volumes, _ = read_mesh_boxes(Path(case))
    return centres, volumes


def mesh_arrays(case: Path):
    case = Path(case).resolve()
    stamp = (case / "constant/polyMesh/points").stat().st_mtime
    return _mesh(str(case), stamp)


def cell_sizes(case: Path, centres: np.ndarray, volumes: np.ndarray):
    """(hx, hy) of each cell [m]: the columns' width and dz from sphvof.json, the height
    V / (hx dz) (rows differ in height on a graded grid)."""
    from .case import case_info
    info = case_info(case)
    if info.get("hx") and info.get("dz"):
        hx, dz = float(info["hx"]), float(info["dz"])
        return np.full(len(volumes), hx), volumes / (hx * dz)
    dz = 2.0 * float(np.min(centres[:, 2]))    # one layer from z = 0 (gmsh's extrusion)
    side = np.sqrt(volumes / dz)               # square cells assumed without sphvof.json
    return side, side


def read_fields(case: Path, time: float) -> dict[str, np.ndarray]:
    """Fields at ``time``: 'C' (n, 3) cell centres [m], 'V' (n,) cell volumes [m^3], 'hx' and
    'hy' (n,) cell width and height [m], 'alpha.water' (n,), 'U' (n, 3) [m/s], 'p_rgh' and 'p'
    (n,) [Pa] (p where written)."""
    from foamlib import FoamFieldFile
    centres, volumes = mesh_arrays(case)
    n = len(volumes)
    d = _time_dir(case, time)
    hx, hy = cell_sizes(case, centres, volumes)
    out = {"C": centres, "V": volumes, "hx": hx, "hy": hy, "time": np.float64(time)}
    for name, shape in (("alpha.water", (n,)), ("U", (n, 3)), ("p_rgh", (n,)), ("p", (n,))):
        path = d / name
        if not path.exists():
            continue
        val = np.asarray(FoamFieldFile(path).internal_field, dtype=float)
        out[name] = np.broadcast_to(val, shape).copy() if val.shape != shape else val
    return out


def water_volume(case: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t, volume of water [m^3]) from the waterVolume function object, every step."""
    files = sorted((Path(case) / "postProcessing" / "waterVolume").glob("*/volFieldValue*.dat"))
    if not files:
        raise FileNotFoundError(f"no waterVolume output in {case}/postProcessing")
    rows = []
    for f in files:
        for line in f.read_text().splitlines():
            if line.strip() and not line.startswith("#"):
                rows.append([float(v) for v in line.split()[:2]])
    arr = np.array(sorted(rows))
    return arr[:, 0], arr[:, 1]


def sensor_records(case: Path, scene) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{sensor: (t, p)}: each wall sensor's mean over its face points of the wall-face pressure
    (the ``sensors`` patchProbes output, every time step; a restarted run's later time folders
    win); {} for a scene without sensors or a case without the output."""
    from scenes import geometry as geo
    names = [s.name for s in scene.outputs.sensors]
    rows: dict[float, list[float]] = {}
    for f in sorted((Path(case) / "postProcessing" / "sensors").glob("*/p"), key=lambda f: float(f.parent.name)):
        for line in f.read_text().splitlines():
            if line.strip() and not line.startswith("#"):
                vals = [float(v) for v in line.split()]
                rows[vals[0]] = vals[1:]
    if not names or not rows:
        return {}
    t = np.array(sorted(rows))
    p = np.array([rows[v] for v in t])
    k = geo.SENSOR_POINTS
    if p.shape[1] != k * len(names):
        raise ValueError(f"{case}: {p.shape[1]} sensor points in postProcessing/sensors, expected "
                         f"{k} per sensor for {names}")
    return {name: (t, p[:, i * k:(i + 1) * k].mean(axis=1)) for i, name in enumerate(names)}


def water_outflow(case: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t, cumulative water volume that left through the open patches [m^3]): each step's
    flux sum(alpha.water phi) times that step's dt, summed over the patches."""
    base = Path(case) / "postProcessing"
    total: dict[float, float] = {}
    for f in sorted(base.glob("waterOutflow_*/*/surfaceFieldValue*.dat")):
        for line in f.read_text().splitlines():
            if line.strip() and not line.startswith("#"):
                t, q = (float(v) for v in line.split()[:2])
                total[t] = total.get(t, 0.0) + q
    if not total:
        return np.zeros(0), np.zeros(0)
    t = np.array(sorted(total))
    q = np.array([total[x] for x in t])
    dt = np.diff(np.concatenate([[0.0], t]))
    return t, np.cumsum(q * dt)


def water_balance(case: Path) -> dict:
    """Water volume in the domain, and the volume balance with what left through open
    patches: drift = V(end)/V(0) - 1, balance_drift = (V(end) + out(end))/V(0) - 1."""
    t, vol = water_volume(case)
    t_o, out = water_outflow(case)
    out_at = np.interp(t, t_o, out) if len(t_o) else np.zeros_like(t)
    v0 = float(vol[0])
    bal = (vol + out_at) / v0 - 1.0
    return {"initial": v0, "final": float(vol[-1]), "drift": float(vol[-1] / v0 - 1.0),
            "max_abs_drift": float(np.abs(vol / v0 - 1.0).max()),
            "left_through_open_patches": float(out_at[-1]),
            "balance_drift": float(bal[-1]), "max_abs_balance_drift": float(np.abs(bal).max())}


def _sampled(case: Path) -> dict[float, Path]:
    base = Path(case) / "postProcessing" / "lines"
    if not base.is_dir():
        return {}
    return {float(p.name): p for p in base.iterdir() if p.is_dir() and is_time_name(p.name)}


def set_files(folder: Path, set_name: str, field: str) -> list[Path]:
    """The raw files of the parts of one sampled line (:func:`foam_cases.dictionaries.line_parts`)
    that hold ``field``, in part order: NAME_partK_FIELDS.xy, FIELDS the set's fields of one type
    joined by "_"."""
    pat = re.compile(rf"^{re.escape(set_name)}_part(\d+)_(.+)\.xy$")
    found = []
    for f in folder.glob(f"{set_name}_part*.xy"):
        m = pat.match(f.name)
        if m and field in m.group(2).split("_"):
            found.append((int(m.group(1)), f))
    if not found and any(f.name.startswith(f"{set_name}_{field}")
                         for f in folder.glob(f"{set_name}_*.xy")):
        raise FoamError(f"{folder}: the line sets of this case were written by an older sphvof, "
                        "as single lines that stop at the first solid (a baffle section read its "
                        "bottom hole only); rewrite the case with `sphvof foam write` and run it again")
    return [f for _k, f in sorted(found)]


def _read_set(folder: Path, set_name: str, axis: int):
    """(coordinate along the line, alpha) of one sampled line's raw scalar files, or None."""
    coords, alphas = [], []
    for f in set_files(folder, set_name, "alpha.water"):
        fields = f.stem[len(set_name) + 1:].split("_", 1)[1].split("_")
        data = np.loadtxt(f, ndmin=2)
        if data.size == 0:
            continue
        k = fields.index("alpha.water")
        coords.append(data[:, 0])
        alphas.append(data[:, 1 + k])
    if not coords:
        return None
    return np.concatenate(coords), np.concatenate(alphas)


def front_and_height(case: Path, scene=None) -> dict:
    """{'t', 'front', 'height', 'heights': {section: array}} as numpy arrays [s, m]."""
    from .case import case_info, load_case_scene
    case = Path(case)
    scene = scene or load_case_scene(case)
    info = case_info(case)
    hy = info.get("hy")
    o = scene.outputs
    grid = None
    if info.get("nx"):
        from .staircase import grid_from_info
        grid = grid_from_info(info, scene)
    column = next((s for s in o.sections if s.name == "column"), o.sections[0] if o.sections else None)
    sampled = _sampled(case)
    # the front band's rows, as the case's sets were written (a row with no fluid cell has no
    # set; :func:`_read_set` gives None for it)
    front_rows = 0
    if o.fronts and grid is not None:
        front_rows = len(band_rows(grid, o.fronts[0].y_min, o.fronts[0].y_max))
    if sampled and hy:
        ts = np.array(sorted(sampled))
        fronts, heights = [], {s.name: [] for s in o.sections}
        for t in ts:
            folder = sampled[t]
            if o.fronts:
                best = np.nan
                for k in range(front_rows):
                    res = _read_set(folder, front_set_name(o.fronts[0].name, k), 0)
                    if res is not None and (res[1] >= 0.5).any():
                        x = float(res[0][res[1] >= 0.5].max())
                        best = x if np.isnan(best) else max(best, x)
                fronts.append(best)
            for s in o.sections:
                res = _read_set(folder, section_set_name(s.name), 1)
                if res is None:
                    heights[s.name].append(np.nan)
                else:
                    dy = grid.dy[grid.row_of(res[0])] if grid is not None else hy
                    heights[s.name].append(float(np.sum(res[1] * dy)))
        t_out = ts
    else:
        t_out = np.array(output_times(case))
        fronts, heights = [], {s.name: [] for s in o.sections}
        for t in t_out:
            f = read_fields(case, t)
            C, a = f["C"], f["alpha.water"]
            if o.fronts:
                fr = o.fronts[0]
                band = (C[:, 1] >= fr.y_min) & (C[:, 1] <= fr.y_max) & (a >= 0.5)
                fronts.append(float(C[band, 0].max()) if band.any() else np.nan)
            for s in o.sections:
                heights[s.name].append(_column_integral(C, a, f["hy"], s.x))
    h = {k: np.asarray(v, float) for k, v in heights.items()}
    return {"t": np.asarray(t_out, float), "front": np.asarray(fronts, float),
            "height": h[column.name] if column is not None else np.full(len(t_out), np.nan),
            "heights": h}


def _column_integral(C, alpha, hy, x) -> float:
    """Integral of alpha dy along x = const over the column of cells (boxes of heights ``hy``)
    whose centre is nearest x."""
    xs = np.unique(np.round(C[:, 0], 12))
    col = xs[np.argmin(np.abs(xs - x))]
    sel = np.abs(C[:, 0] - col) < 1e-9
    return float(np.sum(alpha[sel] * hy[sel]))


def to_vtk(case: Path, times: list[float] | None = None) -> Path:
    """Convert the case with foamToVTK; returns the VTK folder."""
    args = ["foamToVTK"]
    if times:
        args += ["-time", ",".join(f"{t:g}" for t in times)]
    v1912.tool(Path(case), *args, log="log.foamToVTK")
    return Path(case) / "VTK"


def pyvista_reader(case: Path):
    """pyvista's OpenFOAM reader on the case (``case.foam``), cell data on."""
    import pyvista as pv
    foam = Path(case) / "case.foam"
    if not foam.exists():
        foam.write_text("")
    reader = pv.OpenFOAMReader(str(foam))
    reader.enable_all_cell_arrays()
    return reader


def read_meta(case: Path) -> dict:
    return json.loads((Path(case) / "meta.json").read_text())
