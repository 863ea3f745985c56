"""Self-check of the installed OpenFOAM, the orthogonality guard, and ``doctor``.

The self-check is the potential-flow reconstruct test of ``../shared/OPENFOAM.md``: uniform flow
U = (1, 0, 0) through a 20 x 10 box whose interior points are jittered (non-orthogonal faces);
``potentialFoam`` reconstructs the cell velocities from the face fluxes with
``fvc::reconstruct``. A correct reconstruct gives |U_y| of order 1e-2 at most; the broken one
of Debian's v1912 gives |U_y| of order 10. interFoam uses the same reconstruct in its
pressure-velocity coupling, so where the test fails interFoam blows up on non-orthogonal
meshes and :func:`guard_orthogonal` refuses them.
"""
from __future__ import annotations

import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from . import v1912
from .errors import FoamError

UY_TOLERANCE = 0.1          # |U_y| / |U| a correct reconstruct stays far below
NON_ORTHO_TOLERANCE = 1e-3  # degrees: checkMesh's "Mesh non-orthogonality Max" of a grid is 0


def _write(path: Path, data: dict, class_: str | None = None) -> None:
    from .case import write_foam_file
    write_foam_file(path, data, class_=class_)


def _block_mesh_dict(nx: int = 20, ny: int = 10) -> dict:
    pts = [[0, 0, 0], [1, 0, 0], [1, 0.5, 0], [0, 0.5, 0],
           [0, 0, 0.05], [1, 0, 0.05], [1, 0.5, 0.05], [0, 0.5, 0.05]]
    return {
        "scale": 1,
        "vertices": pts,
        "blocks": ["hex", [0, 1, 2, 3, 4, 5, 6, 7], [nx, ny, 1], "simpleGrading", [1, 1, 1]],
        "edges": [],
        "boundary": [
            ("inlet", {"type": "patch", "faces": [[0, 4, 7, 3]]}),
            ("outlet", {"type": "patch", "faces": [[1, 2, 6, 5]]}),
            ("sides", {"type": "patch", "faces": [[0, 1, 5, 4], [3, 7, 6, 2]]}),
            ("frontAndBack", {"type": "empty", "faces": [[0, 3, 2, 1], [4, 5, 6, 7]]}),
        ],
    }


def potential_flow_test(jitter: float = 0.25, workdir: Path | None = None) -> dict:
    """Run the reconstruct test; returns {'ok', 'max_abs_Uy', 'non_orthogonality_max'}."""
    from foamlib import FoamFile, FoamCase
    if not v1912.installed():
        raise FoamError(v1912.INSTALL_HINT)
    tmp = Path(workdir) if workdir else Path(tempfile.mkdtemp(prefix="sphvof-selfcheck-"))
    try:
        for sub in ("system", "constant", "0"):
            (tmp / sub).mkdir(parents=True, exist_ok=True)
        _write(tmp / "system/controlDict", {"application": "potentialFoam", "startFrom": "startTime",
                                            "startTime": 0, "stopAt": "endTime", "endTime": 1,
                                            "deltaT": 1, "writeControl": "timeStep",
                                            "writeInterval": 1})
        _write(tmp / "system/blockMeshDict", _block_mesh_dict())
        _write(tmp / "system/fvSchemes", {
            "ddtSchemes": {"default": "steadyState"}, "gradSchemes": {"default": ("Gauss", "linear")},
            "divSchemes": {"default": "none", "div(phi,U)": ("Gauss", "linear")},
            "laplacianSchemes": {"default": ("Gauss", "linear", "corrected")},
            "interpolationSchemes": {"default": "linear"}, "snGradSchemes": {"default": "corrected"}})
        _write(tmp / "system/fvSolution", {
            "solvers": {"Phi": {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-10,
                                "relTol": 0},
                        "p": {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-10,
                              "relTol": 0}},
            "potentialFlow": {"nNonOrthogonalCorrectors": 8}})
        v1912.tool(tmp, "blockMesh", log="log.blockMesh")
        # jitter the interior points (the same in both z layers), deterministic
        pf = FoamFile(tmp / "constant/polyMesh/points")
        pts = np.array(pf[None], dtype=float)
        rng = np.random.default_rng(1912)
        h = 0.05
        xy = np.round(pts[:, :2] / h * 1e6).astype(np.int64)
        interior = (pts[:, 0] > 1e-9) & (pts[:, 0] < 1 - 1e-9) & (pts[:, 1] > 1e-9) & \
                   (pts[:, 1] < 0.5 - 1e-9)
        keys, inv = np.unique(xy, axis=0, return_inverse=True)
        shift = rng.uniform(-jitter * h, jitter * h, size=(len(keys), 2))[inv.ravel()]
        pts[interior, :2] += shift[interior]
        with pf:
            pf[None] = pts
        from .case import write_foam_file
        bc_u = {"inlet": {"type": "fixedValue", "value": [1.0, 0.0, 0.0]},
                "outlet": {"type": "zeroGradient"}, "sides": {"type": "slip"},
                "frontAndBack": {"type": "empty"}}
        bc_p = {"inlet": {"type": "zeroGradient"}, "outlet": {"type": "fixedValue", "value": 0.0},
                "sides": {"type": "zeroGradient"}, "frontAndBack": {"type": "empty"}}
        write_foam_file(tmp / "0/U", {"dimensions": [0, 1, -1, 0, 0, 0, 0],
                                      "internalField": [1.0, 0.0, 0.0], "boundaryField": bc_u},
                        field=True)
        write_foam_file(tmp / "0/p", {"dimensions": [0, 2, -2, 0, 0, 0, 0],
                                      "internalField": 0.0, "boundaryField": bc_p}, field=True)
        from .mesh import check_mesh
        check = check_mesh(tmp)
        v1912.tool(tmp, "potentialFoam", log="log.potentialFoam")
        U = np.asarray(FoamCase(tmp)[0]["U"].internal_field, dtype=float)
        if U.ndim == 1:
            U = np.tile(U, (1, 1))
        uy = float(np.max(np.abs(U[:, 1])))
        return {"ok": bool(uy < UY_TOLERANCE), "max_abs_Uy": uy,
                "non_orthogonality_max": check["non_orthogonality_max"]}
    finally:
        if workdir is None:
            shutil.rmtree(tmp, ignore_errors=True)


@lru_cache(maxsize=1)
def reconstruct_ok() -> dict:
    """The self-check, run once per process."""
    return potential_flow_test()


def guard_orthogonal(non_ortho_max: float | None) -> None:
    """Refuse a non-orthogonal mesh where the installed OpenFOAM fails the self-check."""
    if non_ortho_max is None or non_ortho_max <= NON_ORTHO_TOLERANCE:
        return
    res = reconstruct_ok()
    if not res["ok"]:
        raise FoamError(
            f"refusing a non-orthogonal mesh (max non-orthogonality {non_ortho_max:.3g} deg): "
            f"the installed OpenFOAM {v1912.version()} fails the potential-flow reconstruct "
            f"self-check (|U_y| = {res['max_abs_Uy']:.3g} for uniform U = (1, 0, 0) on a jittered "
            "mesh; a correct fvc::reconstruct gives < 0.1), and interFoam, which uses that "
            "reconstruct, diverges on such meshes within a few hundred steps. Use an "
            "axis-aligned orthogonal mesh (`sphvof foam write` makes one) or another OpenFOAM.")


def _run(args: list[str]) -> str:
    try:
        return subprocess.run(args, capture_output=True, text=True, timeout=30,
                              env=v1912.env()).stdout
    except (OSError, subprocess.SubprocessError):
        return ""


def doctor() -> list[tuple[str, bool, str]]:
    """(piece, ok, detail) for every external piece the VOF side needs (and numba's threads)."""
    rows: list[tuple[str, bool, str]] = []
    if v1912.installed():
        rows.append(("OpenFOAM", True, f"{shutil.which(v1912.SOLVER)} {v1912.version()}"))
        try:
            res = reconstruct_ok()
            detail = (f"potential-flow reconstruct |U_y| = {res['max_abs_Uy']:.3g} "
                      f"({'correct' if res['ok'] else 'BROKEN: only orthogonal meshes are run'})")
            # a broken reconstruct is a known limitation, handled by orthogonal meshes: ok
            rows.append(("OpenFOAM self-check", True, detail))
        except FoamError as err:
            rows.append(("OpenFOAM self-check", False, str(err).splitlines()[0]))
        for exe in ("gmshToFoam", "checkMesh", "decomposePar", "reconstructPar", "foamToVTK"):
            path = shutil.which(exe)
            rows.append((exe, path is not None, path or "missing"))
    else:
        rows.append(("OpenFOAM", False, v1912.INSTALL_HINT))
    try:
        import gmsh
        rows.append(("gmsh", True, f"Python API {gmsh.__version__}"))
    except Exception as err:   # noqa: BLE001 - any import failure is the answer
        rows.append(("gmsh", False, f"cannot import gmsh: {err}; pip install gmsh"))
    try:
        import foamlib
        rows.append(("foamlib", True, foamlib.__version__))
    except Exception as err:   # noqa: BLE001
        rows.append(("foamlib", False, f"cannot import foamlib: {err}; pip install foamlib"))
    mpirun = shutil.which("mpirun")
    if mpirun:
        first = (_run(["mpirun", "--version"]).splitlines() or ["?"])[0]
        rows.append(("MPI", True, f"{mpirun}: {first}"))
    else:
        rows.append(("MPI", False, "no mpirun (serial runs only); apt-get install openmpi-bin"))
    try:
        import numba
        rows.append(("numba threads", True,
                     f"{numba.get_num_threads()} of {numba.config.NUMBA_NUM_THREADS} "
                     f"(numba {numba.__version__}, layer {numba.config.THREADING_LAYER})"))
    except Exception as err:   # noqa: BLE001
        rows.append(("numba threads", False, f"cannot import numba: {err}"))
    return rows
