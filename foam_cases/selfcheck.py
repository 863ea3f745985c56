"""Self-checks of the installed OpenFOAM, the orthogonality guard, and ``doctor``.

Two checks, each a real run of the installed tools:

- :func:`interfoam_test`, the one that decides whether OpenFOAM works: the ``interFoam`` found on
  PATH runs a few time steps of a water tank at rest (10 x 10 orthogonal cells, the project's own
  schemes and solver settings) and is judged on its result: it reached its end time and wrote
  finite fields, alpha.water in [0, 1], the water volume kept. A program that only answers to
  its name (a version banner, exit 0) fails it.
- :func:`potential_flow_test`, the reconstruct test of ``../shared/OPENFOAM.md``: uniform flow
  U = (1, 0, 0) through a 20 x 10 box whose interior points are jittered (non-orthogonal faces);
  ``potentialFoam`` reconstructs the cell velocities from the face fluxes with
  ``fvc::reconstruct``. A correct reconstruct gives |U_y| of order 1e-2 at most; the broken one
  of Debian's v1912 gives |U_y| of order 10. interFoam uses the same reconstruct in its
  pressure-velocity coupling, so where the test fails interFoam blows up on non-orthogonal
  meshes and :func:`guard_orthogonal` refuses them. Orthogonal meshes are unaffected, so a
  failed reconstruct is information (which meshes run), not a broken installation.
"""
from __future__ import annotations

import re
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


# the interFoam self-check: a 0.1 x 0.1 m tank, 1 cm cells, water in the lower half, open top
TANK_CELLS = 10
TANK_SIZE = 0.1             # m
TANK_STEPS = 5
TANK_DT = 1e-3              # s
ALPHA_TOLERANCE = 1e-6      # alpha.water may leave [0, 1] by this much (solver tolerances)
VOLUME_TOLERANCE = 1e-6     # relative change of the water volume a closed tank at rest allows
SPEED_LIMIT = 0.05          # m/s: water at rest stays far below (a few mm/s of start-up flow)


def _tank_files() -> dict[str, tuple[dict, dict]]:
    """The tank's dictionaries (path: (data, options for write_foam_file)), with the schemes,
    solver settings and boundary conditions of every case sphvof writes."""
    from . import dictionaries as D
    L, n, dz = TANK_SIZE, TANK_CELLS, TANK_SIZE / TANK_CELLS
    pts = [[0, 0, 0], [L, 0, 0], [L, L, 0], [0, L, 0], [0, 0, dz], [L, 0, dz], [L, L, dz], [0, L, dz]]
    end = TANK_STEPS * TANK_DT
    return {
        "system/controlDict": ({"application": v1912.SOLVER, "startFrom": "startTime", "startTime": 0,
                                "stopAt": "endTime", "endTime": end, "deltaT": TANK_DT,
                                "writeControl": "timeStep", "writeInterval": TANK_STEPS,
                                "writeFormat": "ascii", "writePrecision": 12, "timeFormat": "general",
                                "timePrecision": 6, "adjustTimeStep": False, "maxCo": 1.0,
                                "maxAlphaCo": 1.0, "maxDeltaT": TANK_DT,
                                "runTimeModifiable": False}, {}),
        "system/blockMeshDict": ({
            "scale": 1, "vertices": pts,
            "blocks": ["hex", [0, 1, 2, 3, 4, 5, 6, 7], [n, n, 1], "simpleGrading", [1, 1, 1]],
            "edges": [],
            "boundary": [
                ("walls", {"type": "wall", "faces": [[0, 4, 7, 3], [1, 2, 6, 5], [0, 1, 5, 4]]}),
                ("atmosphere", {"type": "patch", "faces": [[3, 7, 6, 2]]}),
                ("frontAndBack", {"type": "empty", "faces": [[0, 3, 2, 1], [4, 5, 6, 7]]}),
            ]}, {}),
        "system/fvSchemes": (D.fv_schemes(), {}),
        "system/fvSolution": (D.fv_solution(), {}),
        "constant/transportProperties": ({
            "phases": ["water", "air"],
            "water": {"transportModel": "Newtonian", "nu": 1e-6, "rho": 1000.0},
            "air": {"transportModel": "Newtonian", "nu": 1.48e-5, "rho": 1.0},
            "sigma": D.SURFACE_TENSION}, {}),
        f"constant/{v1912.TURBULENCE_FILE}": (D.turbulence_properties(), {}),
        "constant/g": ({"dimensions": [0, 1, -2, 0, 0, 0, 0], "value": [0.0, -9.81, 0.0]},
                       {"class_": "uniformDimensionedVectorField"}),
    }


def interfoam_test(workdir: Path | None = None) -> dict:
    """Run the tank with the ``interFoam`` on PATH; returns {'ok', 'detail'} and, when it got
    that far, the end time reached, alpha's range, the relative volume change and the largest
    speed. ``ok`` only when interFoam exited 0, logged its end, and wrote the end time's fields,
    finite and within the tolerances above."""
    from foamlib import FoamCase
    from .case import write_foam_file
    from .mesh import read_mesh_boxes
    if not v1912.installed():
        return {"ok": False, "detail": v1912.INSTALL_HINT}
    tmp = Path(workdir) if workdir else Path(tempfile.mkdtemp(prefix="sphvof-interfoam-"))
    end = TANK_STEPS * TANK_DT
    try:
        for rel, (data, opts) in _tank_files().items():
            write_foam_file(tmp / rel, data, **opts)
        v1912.tool(tmp, "blockMesh", log="log.blockMesh", timeout=60)
        centres, volumes = read_mesh_boxes(tmp)[:2]
        alpha0 = (centres[:, 1] < TANK_SIZE / 2).astype(float)
        from . import dictionaries as D
        bcs = D.boundary_conditions({"walls": "wall", "atmosphere": "atmosphere", "frontAndBack": "empty"})
        write_foam_file(tmp / "0/alpha.water", D.field_alpha(alpha0, bcs), field=True)
        write_foam_file(tmp / "0/U", D.field_U(np.zeros((len(alpha0), 3)), bcs), field=True)
        write_foam_file(tmp / "0/p_rgh", D.field_p_rgh(bcs), field=True)
        exe = shutil.which(v1912.SOLVER)
        try:
            proc = v1912.tool(tmp, v1912.SOLVER, log="log.interFoam", timeout=60, check=False)
        except subprocess.TimeoutExpired:
            return {"ok": False, "detail": f"{exe} did not finish {TANK_STEPS} steps of a 100-cell tank in 60 s"}
        log = proc.stdout + proc.stderr
        times = [float(m.group(1)) for m in map(v1912.RE_TIME.match, log.splitlines()) if m]
        t_end = max(times, default=None)
        fail = None
        if proc.returncode != 0:
            fail = f"exited with code {proc.returncode}"
        elif any(m in log for m in v1912.FATAL_MARKERS):
            fail = "reported a fatal error"
        elif t_end is None or abs(t_end - end) > 1e-9 or not re.search(r"^End\s*$", log, re.M):
            fail = f"did not run to its end time {end:g} s (last time logged: {t_end})"
        if fail is None and not (tmp / f"{end:g}").is_dir():
            fail = f"wrote no time folder {end:g}"
        res = {"t_end": t_end}
        if fail is None:
            try:
                step = FoamCase(tmp)[f"{end:g}"]
                alpha = np.asarray(step["alpha.water"].internal_field, dtype=float)
                U = np.asarray(step["U"].internal_field, dtype=float).reshape(-1, 3)
                p_rgh = np.asarray(step["p_rgh"].internal_field, dtype=float)
            except Exception as err:   # noqa: BLE001 - an unreadable field is the answer
                fail = f"wrote fields that cannot be read ({type(err).__name__}: {err})"
            else:
                alpha = np.broadcast_to(alpha, alpha0.shape)
                fields = (alpha, U, np.broadcast_to(p_rgh, alpha0.shape))
                dv = float(alpha @ volumes / (alpha0 @ volumes) - 1.0)
                speed = float(np.max(np.linalg.norm(U, axis=1)))
                res |= {"alpha_range": [float(alpha.min()), float(alpha.max())],
                        "volume_change": dv, "max_speed": speed}
                if not all(np.isfinite(f).all() for f in fields):
                    fail = "wrote non-finite fields"
                elif alpha.min() < -ALPHA_TOLERANCE or alpha.max() > 1 + ALPHA_TOLERANCE:
                    fail = f"wrote alpha.water outside [0, 1]: [{alpha.min():.3g}, {alpha.max():.3g}]"
                elif abs(dv) > VOLUME_TOLERANCE:
                    fail = f"changed the water volume by {dv:.3g} (allowed {VOLUME_TOLERANCE:g})"
                elif speed > SPEED_LIMIT:
                    fail = f"moved water at rest at up to {speed:.3g} m/s (allowed {SPEED_LIMIT:g})"
        if fail is not None:
            return res | {"ok": False, "detail": f"{exe} {fail} on a {TANK_CELLS} x {TANK_CELLS}-cell "
                                                  f"water tank; its output: {_telling_line(log)!r}"}
        return res | {"ok": True, "detail": (
            f"{exe} ran a {TANK_CELLS} x {TANK_CELLS}-cell water tank to t = {end:g} s: alpha.water in "
            f"[{res['alpha_range'][0]:.2g}, {res['alpha_range'][1]:.6g}], volume change {dv:.1e}, "
            f"max |U| = {speed:.1e} m/s")}
    except FoamError as err:
        return {"ok": False, "detail": "the tank could not be set up: " + " ".join(str(err).split())[:300]}
    finally:
        if workdir is None:
            shutil.rmtree(tmp, ignore_errors=True)


def _telling_line(log: str) -> str:
    """The line of a solver's output that says most: the first after a FOAM FATAL header, else
    the last non-empty one (at most 120 characters)."""
    lines = [ln.strip() for ln in log.splitlines() if ln.strip()]
    for k, ln in enumerate(lines):
        if "FOAM FATAL" in ln and k + 1 < len(lines):
            return lines[k + 1][:120]
    return (lines[-1] if lines else "(no output)")[:120]


@lru_cache(maxsize=1)
def interfoam_ok() -> dict:
    """The interFoam self-check, run once per process."""
    return interfoam_test()


def _run(args: list[str]) -> str:
    try:
        return subprocess.run(args, capture_output=True, text=True, timeout=30,
                              env=v1912.env()).stdout
    except (OSError, subprocess.SubprocessError):
        return ""


def doctor() -> list[tuple[str, bool, str]]:
    """(piece, ok, detail) for every external piece the VOF side needs (and numba's threads);
    OpenFOAM is judged by :func:`interfoam_test`, the reconstruct test is reported as
    information."""
    rows: list[tuple[str, bool, str]] = []
    if v1912.installed():
        rows.append(("OpenFOAM", True, f"{shutil.which(v1912.SOLVER)} {v1912.version() or 'version unknown'}"))
        res = interfoam_ok()
        rows.append(("OpenFOAM self-check", res["ok"], res["detail"]))
        try:
            res = reconstruct_ok()
            # a broken reconstruct is a known limitation, handled by running orthogonal meshes only:
            # information, not a failure
            rows.append(("fvc::reconstruct", True,
                         f"potential-flow |U_y| = {res['max_abs_Uy']:.3g} "
                         f"({'correct' if res['ok'] else 'BROKEN: only orthogonal meshes are run'})"))
        except FoamError as err:
            rows.append(("fvc::reconstruct", False, str(err).splitlines()[0]))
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
