"""One pure function per OpenFOAM file, returning Python data that foamlib writes.

Nothing here touches the disk. Values are SI. Multi-word entries (``Gauss linear``) are tuples
of words; lists are Python lists; sub-dictionaries are dicts. The solver presets follow the
v1912 ``damBreak`` tutorial (laminar interFoam, MULES with semi-implicit correction).
"""
from __future__ import annotations

import math

import numpy as np

from scenes import geometry as geo
from scenes.model import Scene

from . import effects as fx
from . import v1912
from .staircase import FRONT_BACK, Grid

FIELDS_SAMPLED = ["alpha.water", "p_rgh", "p", "U"]


# ----------------------------------------------------------------------------------------------
# system/
# ----------------------------------------------------------------------------------------------
def write_interval(scene: Scene) -> float:
    """The field write interval: outputs.interval, or for an explicit list of outputs.times the
    largest step that hits every listed time (the runner removes the unlisted ones)."""
    o = scene.outputs
    if o.times:
        us = [round(t * 1e6) for t in o.times if t > 0]
        step = 0
        for u in us:
            step = math.gcd(step, u)
        return step * 1e-6 if step else scene.numerics.end_time
    return o.interval if o.interval > 0 else scene.numerics.end_time


def initial_dt(scene: Scene, cell: float) -> float:
    """A safe first step: a tenth of cell / U, interFoam then adapts dt to maxCo. U is the
    largest of sqrt(2 |g| H) (g the case's body acceleration, :func:`acceleration`; H the
    water's height), the water's initial speeds and the capillary wave speed at the cell size,
    sqrt(2 pi sigma / (rho_w cell)), which bounds the step where nothing else moves (no body
    force, water at rest); at most maxDeltaT, the write and the sample interval."""
    ys = [p[1] for w in scene.geometry.water for p in w.polygon]
    H = max(max(ys) - min(ys), cell)
    g = math.hypot(*acceleration(scene))
    capillary = math.sqrt(2 * math.pi * SURFACE_TENSION / (scene.fluid.rho0 * cell))
    speeds = [math.sqrt(2 * g * H), capillary]
    speeds += [math.hypot(*w.velocity) for w in scene.geometry.water]
    caps = [MAX_DELTA_T, write_interval(scene)] + [t for t in [scene.outputs.sample_interval] if t > 0]
    return float(f"{min(0.1 * cell / max(speeds), *caps):.3g}")


MAX_DELTA_T = 1.0   # s, controlDict maxDeltaT


def control_dict(scene: Scene, cell: float, functions: dict, max_co: float = 1.0,
                 max_alpha_co: float = 1.0, write_format: str = "binary") -> dict:
    """The solver's controlDict. Its fields are written in binary: exact doubles (ASCII at
    writePrecision 8 rounds them), and on the dam break's 17 433 cells, 100 writes, interFoam took
    9 % less time and reading one time's fields with foamlib 7 times less (8 ms, not 55 ms).
    The mesh tools run under an ASCII one (``write_format="ascii"``, :func:`foam_cases.case.write_case`),
    so constant/polyMesh stays text that a person and a regular expression can read."""
    return {
        "application": v1912.SOLVER,
        "startFrom": "startTime",
        "startTime": 0,
        "stopAt": "endTime",
        "endTime": scene.numerics.end_time,
        "deltaT": initial_dt(scene, cell),
        "writeControl": "adjustableRunTime",
        "writeInterval": write_interval(scene),
        "purgeWrite": 0,
        "writeFormat": write_format,
        "writePrecision": 8,
        "writeCompression": False,
        "timeFormat": "general",
        "timePrecision": 6,
        "runTimeModifiable": True,
        "adjustTimeStep": True,
        "maxCo": max_co,
        "maxAlphaCo": max_alpha_co,
        "maxDeltaT": MAX_DELTA_T,
        "functions": functions,
    }


def fv_schemes() -> dict:
    return {
        "ddtSchemes": {"default": "Euler"},
        "gradSchemes": {"default": ("Gauss", "linear")},
        "divSchemes": {
            "div(rhoPhi,U)": ("Gauss", "linearUpwind", "grad(U)"),
            "div(phi,alpha)": ("Gauss", "vanLeer"),
            "div(phirb,alpha)": ("Gauss", "linear"),
            "div(((rho*nuEff)*dev2(T(grad(U)))))": ("Gauss", "linear"),
            "default": "none",
        },
        "laplacianSchemes": {"default": ("Gauss", "linear", "corrected")},
        "interpolationSchemes": {"default": "linear"},
        "snGradSchemes": {"default": "corrected"},
    }


def fv_solution() -> dict:
    # p_rgh: GAMG (as in OpenFOAM's interFoam wave tutorials) rather than the damBreak tutorial's
    # PCG/DIC, same tolerances. PCG's iterations grow with the mesh (54 per solve on the 5 mm dam
    # break in a 0.8 m tank, 81 in a 1.6 m one; cost ~ cells^1.5), GAMG's stay about constant.
    p_rgh = {"solver": "GAMG", "smoother": "DIC", "tolerance": 1e-7, "relTol": 0.05}
    return {
        "solvers": {
            '"alpha.water.*"': {"nAlphaCorr": 2, "nAlphaSubCycles": 1, "cAlpha": 1,
                                "MULESCorr": True, "nLimiterIter": 3, "solver": "smoothSolver",
                                "smoother": "symGaussSeidel", "tolerance": 1e-8, "relTol": 0},
            '"pcorr.*"': {"solver": "GAMG", "smoother": "DIC", "tolerance": 1e-5,
                          "relTol": 0},
            "p_rgh": p_rgh,
            "p_rghFinal": {**p_rgh, "relTol": 0},
            '"U.*"': {"solver": "smoothSolver", "smoother": "symGaussSeidel",
                      "tolerance": 1e-6, "relTol": 0},
        },
        "PIMPLE": {"momentumPredictor": False, "nOuterCorrectors": 1, "nCorrectors": 3,
                   "nNonOrthogonalCorrectors": 0},
        "relaxationFactors": {"equations": {'".*"': 1}},
    }


def decompose_par_dict(n: int) -> dict:
    """method simple (scotch and metis are stubs in this package), n x 1 x 1 slabs."""
    return {"numberOfSubdomains": n, "method": "simple",
            "simpleCoeffs": {"n": [n, 1, 1], "delta": 0.001}}


# ----------------------------------------------------------------------------------------------
# constant/
# ----------------------------------------------------------------------------------------------
SURFACE_TENSION = 0.07   # N/m, water-air; the scene contract has no surface tension yet


def transport_properties(scene: Scene) -> dict:
    f = scene.fluid
    return {
        "phases": ["water", "air"],
        "water": {"transportModel": "Newtonian", "nu": f.nu, "rho": f.rho0},
        "air": {"transportModel": "Newtonian", "nu": f.air_nu, "rho": f.air_rho0},
        "sigma": SURFACE_TENSION,
    }


def turbulence_properties() -> dict:
    return {"simulationType": "laminar"}


def acceleration(scene: Scene) -> tuple[float, float]:
    """The body acceleration of the case [m/s^2]: what the scene's effects contribute
    (:func:`foam_cases.effects.body_acceleration`), (0, 0) when none does."""
    return fx.body_acceleration(scene)


def constant_g(scene: Scene) -> dict:
    """constant/g: the body acceleration (:func:`acceleration`); (0 0 0) without one, and then
    p_rgh = p (p_rgh = p - rho g.(x - hRef), hRef = 0)."""
    gx, gy = acceleration(scene)
    return {"dimensions": [0, 1, -2, 0, 0, 0, 0], "value": [gx, gy, 0.0]}


# ----------------------------------------------------------------------------------------------
# function objects from the scene's outputs
# ----------------------------------------------------------------------------------------------
def open_runs(open_: np.ndarray) -> list[tuple[int, int]]:
    """[(a, b)): the index ranges of the contiguous True runs of a 1-D mask."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], open_.astype(np.int8), [0]])))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2])]


def line_parts(name: str, axis: str, fixed: float, along: np.ndarray, open_: np.ndarray,
               z: float) -> list[tuple[str, dict]]:
    """(name, dict) sets that sample the points ``along`` (cell-centre coordinates in ``axis``,
    the other coordinate ``fixed``) where ``open_`` is True: one `uniform` line per contiguous
    run of open cells equally spaced (a run through graded rows is split where the spacing
    changes), named NAME_partK (:func:`part_name`). A `uniform` line in v1912 stops
    where it first leaves the mesh and never re-enters it (a section through the sluice's baffle
    read its bottom hole only), so no line crosses a solid. A run of one cell is a one-point
    `cloud`. (Clouds of every point would do the same, but foamlib takes minutes to parse a
    controlDict with thousands of points.)"""
    def point(c):
        return [fixed, float(c), z] if axis == "y" else [float(c), fixed, z]

    out = []
    for k, (a, b) in enumerate(_even_runs(along, open_runs(open_))):
        if b - a == 1:
            d = {"type": v1912.POINT_SET_TYPE, "axis": axis, "points": [point(along[a])]}
        else:
            d = {"type": v1912.LINE_SET_TYPE, "axis": axis, "start": point(along[a]),
                 "end": point(along[b - 1]), "nPoints": b - a}
        out.append((part_name(name, k), d))
    return out


def _even_runs(along: np.ndarray, runs) -> list[tuple[int, int]]:
    """The runs [(a, b)) split into pieces of equally spaced points (graded rows)."""
    along = np.asarray(along, float)
    out = []
    for a, b in runs:
        s = a
        while s < b:
            e = min(s + 2, b)
            if e - s == 2:
                step = along[s + 1] - along[s]
                tol = 1e-9 * max(abs(step), 1e-300)
                while e < b and abs((along[e] - along[e - 1]) - step) <= tol:
                    e += 1
            out.append((s, e))
            s = e
    return out


def part_name(name: str, k: int) -> str:
    return f"{name}_part{k}"


def band_rows(grid: Grid, y_min, y_max) -> np.ndarray:
    """Row indices whose centres lie in [y_min, y_max] (None: the domain's bound)."""
    y_top = float(grid.y_edges[-1])
    lo = grid.y0 if y_min is None else y_min
    hi = y_top if y_max is None else y_max
    return np.flatnonzero((grid.yc >= lo - 1e-12) & (grid.yc <= hi + 1e-12))


def _column_at(grid: Grid, keep: np.ndarray, x: float) -> np.ndarray:
    """keep of the cell column containing x; on a face between two columns, cells kept on both
    sides (a point on a wall face may not be found in the mesh)."""
    f = (x - grid.x0) / grid.hx
    i = int(np.clip(np.floor(f + 1e-9), 0, grid.nx - 1))
    col = keep[:, i]
    if abs(f - round(f)) < 1e-9 and 0 < round(f) < grid.nx:
        col = col & keep[:, int(round(f)) - 1]
    return col


def function_objects(scene: Scene, grid: Grid, keep: np.ndarray, dz: float,
                     open_patches: tuple[str, ...] = (), wall_patches: tuple[str, ...] = ()) -> dict:
    """Water-volume integral every step; the sections (vertical lines through the cell-centre
    rows, cell values) and the fronts' rows (horizontal lines through the cell centres of each
    row in the band) as line sets through the kept cells ``keep`` (:func:`line_parts`); the
    probes. Sets and probes write every outputs.sample_interval. The wall sensors: ``p`` on the
    wall face nearest each of their face points that faces the water (``scenes.geometry.sensor_face``,
    :func:`sensor_probe_points`), every time step (``patchProbes``; :func:`foam_cases.reader.sensor_records`
    takes each sensor's mean)."""
    o, z = scene.outputs, 0.5 * dz
    every = {"writeControl": "adjustableRunTime", "writeInterval": o.sample_interval}
    fos: dict = {
        "waterVolume": {"type": "volFieldValue", "libs": v1912.FIELD_FO_LIBS,
                        "fields": ["alpha.water"], "operation": "volIntegrate",
                        "regionType": "all", "writeFields": False, "log": False,
                        "writeControl": "timeStep", "writeInterval": 1},
    }
    for patch in open_patches:
        fos[outflow_name(patch)] = {
            "type": "surfaceFieldValue", "libs": v1912.FIELD_FO_LIBS, "regionType": "patch",
            "name": patch, "operation": "weightedSum", "weightField": "alpha.water",
            "fields": ["phi"], "writeFields": False, "log": False,
            "writeControl": "timeStep", "writeInterval": 1}
    sets = []
    for sec in o.sections:
        rows = band_rows(grid, sec.y_min, sec.y_max)
        sets += line_parts(section_set_name(sec.name), "y", float(sec.x), grid.yc[rows],
                           _column_at(grid, keep, sec.x)[rows], z)
    for fr in o.fronts:
        for k, j in enumerate(band_rows(grid, fr.y_min, fr.y_max)):
            sets += line_parts(front_set_name(fr.name, k), "x", float(grid.yc[j]), grid.xc,
                               keep[j, :], z)
    if o.sections:
        fos[SECTIONS_FO] = {"type": "sets", "libs": v1912.SAMPLING_LIBS,
                            "interpolationScheme": "cell", "setFormat": v1912.SET_WRITE_FORMAT,
                            "fields": ["alpha.water", "U"],
                            "sets": section_sets(scene, grid, keep, dz), **every}
    if sets:
        fos["lines"] = {"type": "sets", "libs": v1912.SAMPLING_LIBS,
                        "interpolationScheme": "cell", "setFormat": v1912.SET_WRITE_FORMAT,
                        "fields": FIELDS_SAMPLED,
                        "sets": sets,   # v1912 reads a list of (name, dict)
                        **every}
    if o.sensors and wall_patches:
        bounding = wetted_faces(grid, keep)
        pts = [[*xy, z] for s in o.sensors for face, n in [geo.sensor_face(scene.geometry, s)]
               for xy in sensor_probe_points(grid, bounding, face, n)]
        fos[SENSORS_FO] = {"type": "patchProbes", "libs": v1912.SAMPLING_LIBS, "patches": list(wall_patches),
                           "fields": ["p"], "probeLocations": pts,
                           "writeControl": "timeStep", "writeInterval": 1}
    if o.probes:
        fos["probes"] = {"type": "probes", "libs": v1912.SAMPLING_LIBS,
                         "fields": FIELDS_SAMPLED,
                         "probeLocations": [[p.point[0], p.point[1], z] for p in o.probes],
                         **every}
    return fos


SECTIONS_FO = "sections"
SENSORS_FO = "sensors"


def wetted_faces(grid: Grid, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The faces of the kept (fluid) cells that bound them: towards a removed (solid) cell or the
    domain's edge. Returns (centres (F, 2) [m], unit normals into the fluid cell (F, 2))."""
    xe, ye = grid.x0 + np.arange(grid.nx + 1) * grid.hx, grid.y_edges
    xc, yc = grid.xc, 0.5 * (ye[:-1] + ye[1:])
    pad = np.pad(keep, 1, constant_values=False)
    centres, normals = [], []
    inner = pad[1:-1, 1:-1]
    for (dj, di), (nx_, ny_) in (((0, -1), (1.0, 0.0)), ((0, 1), (-1.0, 0.0)),
                                 ((-1, 0), (0.0, 1.0)), ((1, 0), (0.0, -1.0))):
        # a kept cell whose neighbour (dj, di) is not kept: the face between them faces into it
        nb = pad[1 + dj:pad.shape[0] - 1 + dj, 1 + di:pad.shape[1] - 1 + di]
        j, i = np.nonzero(inner & ~nb)
        if di:
            cx = xe[i + (di > 0)]
            cy = yc[j]
        else:
            cx = xc[i]
            cy = ye[j + (dj > 0)]
        centres.append(np.column_stack([cx, cy]))
        normals.append(np.tile([nx_, ny_], (len(j), 1)))
    return np.vstack(centres), np.vstack(normals)


def sensor_probe_points(grid: Grid, bounding: tuple[np.ndarray, np.ndarray], face: np.ndarray,
                        n) -> list[list[float]]:
    """Where each of a sensor's face points goes for ``patchProbes``, which reads the wall face
    nearest to its point: on the centre of the nearest cell face that bounds the fluid and faces
    the water (its normal into the fluid within 90 degrees of the sensor's normal ``n``), a
    hundredth of a cell into the fluid. The mesh is a staircase, so a point on the wall's path
    can be nearer to a face of the other side of a thin plate (in air), or to the bed beside a
    sensor low on a wall, than to the wetted face it stands for. ``bounding``: the faces that bound
    the fluid, :func:`wetted_faces` (found once for all the sensors of a case)."""
    centres, normals = bounding
    ok = normals @ np.asarray(n, float) > 1e-9
    centres, normals = centres[ok], normals[ok]
    out = []
    eps = 0.01 * min(grid.hx, float(np.min(grid.dy)))
    for x, y in np.asarray(face, float):
        k = int(np.argmin(np.hypot(centres[:, 0] - x, centres[:, 1] - y)))
        out.append([float(centres[k, 0] + eps * normals[k, 0]), float(centres[k, 1] + eps * normals[k, 1])])
    return out


def section_columns(sec, grid: Grid) -> list[tuple[str, float, float]]:
    """The cell-centre columns a section x = sec.x is read from: (suffix, x of the column,
    weight). x between two column centres: both, weighted linearly (on a cell face, the mean:
    the face value); where one column has no cell at a height (a solid), the point lies on a
    wall and counts as phi = 0 (:func:`foam_cases.sections.combine`)."""
    xc = grid.xc
    f = (sec.x - xc[0]) / grid.hx
    il = int(np.clip(np.floor(f + 1e-9), 0, grid.nx - 1))
    frac = float(np.clip(f - il, 0.0, 1.0))
    if frac < 1e-9 or il == grid.nx - 1:
        return [("C", float(xc[il]), 1.0)]
    return [("L", float(xc[il]), 1.0 - frac), ("R", float(xc[il + 1]), frac)]


def section_sets(scene: Scene, grid: Grid, keep: np.ndarray, dz: float) -> list:
    """(name, dict) line sets through the kept cell centres of each section's columns, over the
    section's height (default: the domain's): :func:`line_parts` of each column."""
    out = []
    for sec in scene.outputs.sections:
        rows = band_rows(grid, sec.y_min, sec.y_max)
        for suffix, x, _w in section_columns(sec, grid):
            i = int(round((x - grid.x0) / grid.hx - 0.5))
            out += line_parts(section_column_set(sec.name, suffix), "y", x, grid.yc[rows],
                              keep[rows, i], 0.5 * dz)
    return out


def section_column_set(name: str, suffix: str) -> str:
    from .staircase import patch_name
    return f"sec_{patch_name(name)}_{suffix}"


def outflow_name(patch: str) -> str:
    return "waterOutflow_" + patch


def section_set_name(name: str) -> str:
    from .staircase import patch_name
    return "section_" + patch_name(name)


def front_set_name(name: str, row: int) -> str:
    from .staircase import patch_name
    return f"front_{patch_name(name)}_row{row}"


# ----------------------------------------------------------------------------------------------
# 0/ fields
# ----------------------------------------------------------------------------------------------
def boundary_conditions(kinds: dict[str, str], inlet_values: dict | None = None) -> dict:
    """{field: {patch: bc}} for U, p_rgh and alpha.water from each patch's role."""
    out = {"U": {}, "p_rgh": {}, "alpha.water": {}}
    inlet_values = inlet_values or {}
    for patch, kind in kinds.items():
        if kind == "empty" or patch == FRONT_BACK:
            bcs = v1912.bc_empty()
        elif kind == "wall":
            bcs = v1912.bc_wall()
        elif kind == "atmosphere":
            bcs = v1912.bc_atmosphere()
        elif kind == "outlet":
            bcs = v1912.bc_outlet()
        elif kind == "inlet":
            alpha_f, p0_f = inlet_values[patch]
            bcs = v1912.bc_inlet(alpha_f, p0_f)
        else:
            raise ValueError(f"unknown patch kind {kind!r} for patch {patch!r}")
        for fld, bc in bcs.items():
            out[fld][patch] = bc
    return out


def field_alpha(alpha: np.ndarray, bcs: dict) -> dict:
    return {"dimensions": [0, 0, 0, 0, 0, 0, 0], "internalField": np.asarray(alpha, float),
            "boundaryField": bcs["alpha.water"]}


def field_U(U: np.ndarray, bcs: dict) -> dict:
    U = np.asarray(U, float)
    internal = [0.0, 0.0, 0.0] if not U.any() else U
    return {"dimensions": [0, 1, -1, 0, 0, 0, 0], "internalField": internal,
            "boundaryField": bcs["U"]}


def field_p_rgh(bcs: dict) -> dict:
    return {"dimensions": [1, -1, -2, 0, 0, 0, 0], "internalField": 0.0,
            "boundaryField": bcs["p_rgh"]}


def inlet_level(scene: Scene, patch: str, face_centres: np.ndarray, face_alpha: np.ndarray,
                face_height: float) -> float:
    """The water level an inlet holds [m]: the level an effect of the scene holds there
    (:func:`foam_cases.effects.inlet_level`), else the initial level beside it (the inlet's
    bottom plus the water depth sum(alpha) * face height of the adjacent cells)."""
    level = fx.inlet_level(scene, patch)
    if level is not None:
        return level
    y = face_centres[:, 1]
    h = np.broadcast_to(np.asarray(face_height, float), y.shape)   # per face on graded rows
    return float(np.min(y - h / 2) + np.sum(np.asarray(face_alpha) * h))


def inlet_face_values(scene: Scene, face_centres: np.ndarray, face_height, level: float):
    """A constant-head (total-pressure) inlet holding the level ``level`` beside it.

    alpha.water on each face is its wetted fraction below ``level``; the total pressure in
    p_rgh's terms (p_rgh = p - rho g.(x - 0), hRef = 0) is p0 = rho_w |g| level on every face
    with water (still water at the level: p = rho_w |g| (level - y)) and rho_a |g| y above it
    (p = 0); without a body acceleration p0 = 0 (no head). With U pressureInletOutletVelocity,
    interFoam's totalPressure gives the face p_rgh = p0 - rho |U|^2 / 2 for inflow: water enters
    from rest at the level's head, as from a large reservoir behind the opening."""
    g = math.hypot(*acceleration(scene))
    f = scene.fluid
    y = face_centres[:, 1]
    alpha = np.clip((level - (y - face_height / 2)) / face_height, 0.0, 1.0)
    p0 = np.where(alpha > 0, f.rho0 * g * level, f.air_rho0 * g * y)
    return alpha, p0


# ----------------------------------------------------------------------------------------------
# the whole case as data: {relative path: (foamlib kind, data)}
# ----------------------------------------------------------------------------------------------
def open_patches(kinds: dict[str, str]) -> tuple[str, ...]:
    return tuple(p for p, k in kinds.items() if k in ("atmosphere", "outlet", "inlet"))


def case_files(scene: Scene, grid: Grid, keep: np.ndarray, dz: float, cell: float, kinds: dict, alpha, U,
               inlet_values: dict | None = None) -> dict[str, dict]:
    """Every file of the case as data: the base case and what the scene's effects add
    (:func:`foam_cases.effects.files`; an effect may add files, not replace these)."""
    bcs = boundary_conditions(kinds, inlet_values)
    base = {
        "system/controlDict": control_dict(scene, cell, function_objects(
            scene, grid, keep, dz, open_patches(kinds), tuple(p for p, k in kinds.items() if k == "wall"))),
        "system/fvSchemes": fv_schemes(),
        "system/fvSolution": fv_solution(),
        "constant/transportProperties": transport_properties(scene),
        f"constant/{v1912.TURBULENCE_FILE}": turbulence_properties(),
        "constant/g": constant_g(scene),
        "0/alpha.water": field_alpha(alpha, bcs),
        "0/U": field_U(U, bcs),
        "0/p_rgh": field_p_rgh(bcs),
    }
    extra = fx.files(scene, grid, dz)
    clash = sorted(set(base) & set(extra))
    if clash:
        raise ValueError(f"effects write files of the base case: {clash}")
    return {**base, **extra}
