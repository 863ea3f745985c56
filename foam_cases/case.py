"""Write a complete, standard interFoam case directory for a scene.

The case runs with plain OpenFOAM commands as well (``cd CASE && interFoam``). Beside the
OpenFOAM files it holds ``scene.json`` (the resolved scene), ``sphvof.json`` (mesh and volume
facts), ``mesh.msh`` (the gmsh mesh) and ``case.foam`` (for ParaView / pyvista).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from scenes import scene_hash, scene_to_dict
from scenes import geometry as geo
from scenes.model import Scene
from scenes.provenance import atomic_folder, code_version, write_json

from . import dictionaries as dicts
from . import effects as fx
from . import mesh as meshing
from . import v1912
from .errors import FoamError, MeshError
from .staircase import build_staircase, cell_fractions, graded_rows, grid_from_info, water_reach

CELL_OVER_DX = 2.5


def default_cell(scene: Scene) -> float:
    """Default VOF cell size: 2.5 x the scene's particle spacing (5 mm for the dam break's
    dx = 2 mm). An interface is smeared over 2-3 cells in VOF and over a kernel support
    (2 h = 2.6 dx) in SPH, so the two resolve a free surface similarly. A scene may name its
    own: ``numerics.vof_cell`` (the sluice gate: 0.25 m, as its dx)."""
    if scene.numerics.vof_cell > 0:
        return scene.numerics.vof_cell
    return CELL_OVER_DX * scene.numerics.dx


def write_foam_file(path: Path, data: dict, field: bool = False, class_: str | None = None) -> None:
    """Write one OpenFOAM file from Python data with foamlib."""
    from foamlib import DimensionSet, FoamFieldFile, FoamFile
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists():
        path.unlink()
    if field:
        f = FoamFieldFile(path)
        with f:
            f.dimensions = DimensionSet(*data["dimensions"])
            f.internal_field = data["internalField"]
            f.boundary_field = data["boundaryField"]
        return
    f = FoamFile(path)
    with f:
        for key, value in data.items():
            if key == "dimensions":
                value = DimensionSet(*value)
            f[key] = value
        if class_:
            f.class_ = class_


FIELD_FILES = ("0/alpha.water", "0/U", "0/p_rgh")
CLASSES = {"constant/g": "uniformDimensionedVectorField"}


# The largest background grid written without --force: beyond it the gmsh mesh alone takes
# minutes and an interFoam run days on a workstation (the dam break's 5 mm grid has 37 k cells).
MAX_CELLS = 2_000_000


def check_cells(scene: Scene, cell: float) -> float:
    """The background grid's cell count (its rows graded as the mesh's,
    :func:`foam_cases.staircase.make_grid`); SceneError for a cell size that is not positive
    (a grid beyond MAX_CELLS is refused by :func:`write_case` unless ``force``)."""
    from scenes import SceneError
    if not (math.isfinite(cell) and cell > 0):
        raise SceneError(f"--cell: {cell!r}; allowed: a positive cell size in metres")
    (x0, y0), (x1, y1) = scene.geometry.domain.lower, scene.geometry.domain.upper
    nx = math.ceil((x1 - x0) / cell)
    edges = graded_rows(y0, y1, cell, water_reach(scene), scene.numerics.vof_grading)
    ny = math.ceil((y1 - y0) / cell) if edges is None else len(edges) - 1
    return nx * ny


def write_case(scene: Scene, out: Path, cell: float | None = None, force: bool = False) -> Path:
    """Mesh the scene and write the interFoam case to ``out`` (atomically: a temporary folder
    beside it, renamed when complete; ``out`` must be new, empty or sphvof's unless ``force``,
    scenes.provenance.claim_output). Returns ``out``.

    Raises :class:`scenes.SceneError` (a bad cell size, a grid beyond MAX_CELLS without
    ``force``, an output folder that is not sphvof's), :class:`foam_cases.FoamError` (OpenFOAM
    missing, a tool failed) or :class:`foam_cases.MeshError` (the geometry cannot be meshed at
    this cell size).
    """
    from scenes import SceneError
    from scenes.provenance import claim_output
    cell = float(cell) if cell is not None else default_cell(scene)
    cells = check_cells(scene, cell)
    if cells > MAX_CELLS and not force:
        raise SceneError(f"--cell (or numerics.vof_cell): {cell:g} m makes a background grid of {cells:,} cells; allowed: at most "
                         f"{MAX_CELLS:,} (the limit without --force; cell >= "
                         f"{cell * math.sqrt(cells / MAX_CELLS):.3g} m fits)")
    out = claim_output(out, force)
    if not v1912.installed():
        raise FoamError(v1912.INSTALL_HINT)
    st = build_staircase(scene, cell)
    grid = st.grid
    dy = grid.dy
    dz = grid.h_min
    with atomic_folder(out, force, kind="foam case") as tmp:
        for sub in ("system", "constant", "0"):
            (tmp / sub).mkdir()
        # system files first: the mesh tools need controlDict, checkMesh fvSchemes/fvSolution;
        # the mesh and the cellZones are written in ASCII, the solver's fields in binary (the
        # solver's controlDict, with the patches, is written last)
        write_foam_file(tmp / "system/controlDict",
                        dicts.control_dict(scene, cell, dicts.function_objects(scene, grid, st.keep, dz),
                                           write_format="ascii"))
        write_foam_file(tmp / "system/fvSchemes", dicts.fv_schemes())
        write_foam_file(tmp / "system/fvSolution", dicts.fv_solution())
        kinds = meshing.write_msh(st, tmp / "mesh.msh", dz)
        meshing.to_foam(tmp, tmp / "mesh.msh", kinds)
        check = meshing.check_mesh(tmp)
        if not check["ok"] or check["directions"] != 2:
            raise MeshError(f"checkMesh failed on the staircase mesh of {scene.name!r} "
                            f"(cell {cell:g} m): {check['failed_checks'] or check}; see "
                            "log.checkMesh in the case")
        from .selfcheck import guard_orthogonal
        guard_orthogonal(check["non_orthogonality_max"])

        centres, volumes, patches = meshing.read_mesh_boxes(tmp)
        i = np.clip(np.floor((centres[:, 0] - grid.x0) / grid.hx).astype(int), 0, grid.nx - 1)
        j = grid.row_of(centres[:, 1])
        alpha_grid = np.zeros((grid.ny, grid.nx))
        U_grid = np.zeros((grid.ny, grid.nx, 3))
        region_volumes = {}
        for region in scene.geometry.water:
            poly = geo.water_polygon(scene.geometry, region)
            frac = cell_fractions(poly, grid, st.keep)
            region_volumes[region.name] = {"exact": geo.polygon_area(poly) * dz,
                                           "mesh": float((frac * dy[:, None]).sum()) * grid.hx * dz}
            alpha_grid += frac
            U_grid[..., 0] += frac * region.velocity[0]
            U_grid[..., 1] += frac * region.velocity[1]
        alpha_grid = np.clip(alpha_grid, 0.0, 1.0)
        alpha = alpha_grid[j, i]
        U = U_grid[j, i]

        inlet_values, inlet_levels = {}, {}
        for name, kind in kinds.items():
            if kind == "inlet":
                fc, owners = patches[name]
                face_h = dy[grid.row_of(fc[:, 1])] if np.ptp(fc[:, 0]) < 1e-12 else grid.hx
                eta = dicts.inlet_level(scene, name, fc, alpha[owners], face_h)
                inlet_values[name] = dicts.inlet_face_values(scene, fc, face_h, eta)
                inlet_levels[name] = eta

        files = dicts.case_files(scene, grid, st.keep, dz, cell, kinds, alpha, U, inlet_values)
        for rel, data in files.items():
            if rel in ("system/fvSchemes", "system/fvSolution", "system/controlDict"):
                continue   # already written; the solver's controlDict after the mesh tools
            write_foam_file(tmp / rel, data, field=rel in FIELD_FILES, class_=CLASSES.get(rel))
        (tmp / "case.foam").write_text("")
        zones = {}
        if "system/topoSetDict" in files:
            v1912.tool(tmp, "topoSet", log="log.topoSet")
            want = fx.cell_zones(scene, grid)
            zones = {k: n for k, n in meshing.cell_zone_sizes(tmp).items() if k in want}
            if sorted(zones) != sorted(want) or not all(zones.values()):
                raise FoamError(f"topoSet made the cellZones {zones} of the scene's effects; "
                                f"expected non-empty zones {want} (see log.topoSet in the case)")
        write_foam_file(tmp / "system/controlDict", files["system/controlDict"])

        exact_area = sum(geo.polygon_area(geo.water_polygon(scene.geometry, w)) for w in scene.geometry.water)
        water_mesh = float(np.sum(alpha * volumes))
        info = {
            "scene": scene.name, "scene_hash": scene_hash(scene),
            "cell": cell, "hx": grid.hx, "hy": float(dy.min()), "hy_max": float(dy.max()),
            "dz": dz, "nx": grid.nx, "ny": grid.ny,
            "graded": not grid.uniform,
            "y_edges": [] if grid.uniform else [float(v) for v in grid.y_edges],
            "cells": int(len(volumes)), "background_cells": grid.nx * grid.ny,
            "removed_cells": int(grid.nx * grid.ny - st.n_cells),
            "rectangles": len(st.rects), "patches": kinds,
            "non_orthogonality_max": check["non_orthogonality_max"],
            "water_volume_exact": exact_area * dz,
            "water_volume_mesh": water_mesh,
            "water_volume_error": water_mesh / (exact_area * dz) - 1.0,
            "inlet_levels": inlet_levels,
            "water_regions": region_volumes,   # per region: exact vs on the mesh [m^3]
            "cell_zones": zones,
            "effects_not_modelled": list(fx.not_modelled(scene)),   # SPH numerics, no VOF term
            "openfoam": v1912.version(), "code_version": code_version(),
        }
        write_json(tmp / "sphvof.json", info)
        write_json(tmp / "scene.json", scene_to_dict(scene))
    return out


def load_case_scene(case: Path) -> Scene:
    """The scene stored in a case written by :func:`write_case`."""
    from scenes import scene_from_dict
    import json
    data = json.loads((Path(case) / "scene.json").read_text())
    preset = data.pop("preset", "")
    # scene_to_dict writes a wall's default thickness 0.0, which the loader's range (0, inf]
    # rejects on the way back: drop it (the default) so the round trip works
    for wall in data.get("geometry", {}).get("walls", []):
        if wall.get("thickness") == 0.0:
            wall.pop("thickness")
    return scene_from_dict(data, preset, force=True)   # it was written: what --force let through reopens


def case_grid(case: Path, scene: Scene | None = None):
    """The background grid a case was written on (:func:`foam_cases.staircase.grid_from_info`)."""
    scene = scene or load_case_scene(case)
    return grid_from_info(case_info(case), scene)


def case_info(case: Path) -> dict:
    import json
    p = Path(case) / "sphvof.json"
    return json.loads(p.read_text()) if p.exists() else {}

