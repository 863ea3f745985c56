"""Everything specific to the installed OpenFOAM (Debian's ESI v1912) in one place.

Another OpenFOAM version should need changes here only: how tools are called (environment),
which file names and keywords the solver reads, how the log is written, and which boundary
condition and function-object names exist. Facts quoted here are verified in
``../shared/OPENFOAM.md``.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from functools import lru_cache
from pathlib import Path

SOLVER = "interFoam"
PROJECT_DIR = "/usr/share/openfoam"   # WM_PROJECT_DIR: without it every tool dies ("etc entry")
INSTALL_HINT = ("OpenFOAM is not installed (no `interFoam` on PATH). Install Debian's package with "
                "`sudo apt-get install -y openfoam` (or run `bash scripts/install.sh` from the "
                "repository root), then try again.")

# file and keyword names this version reads
TURBULENCE_FILE = "turbulenceProperties"    # later versions: momentumTransport
LINE_SET_TYPE = "uniform"   # v1912 has no lineUniform; it stops where the line first leaves
                            # the mesh (dictionaries.line_parts keeps each line in the fluid)
POINT_SET_TYPE = "cloud"
SET_WRITE_FORMAT = "raw"
SAMPLING_LIBS = ["sampling"]
FIELD_FO_LIBS = ["fieldFunctionObjects"]

# solver log lines (interFoam, v1912)
RE_TIME = re.compile(r"^Time = ([0-9.eE+-]+)\s*$")
RE_COURANT = re.compile(r"^Courant Number mean: ([0-9.eE+-]+|nan|inf) max: ([0-9.eE+-]+|nan|inf)")
RE_ALPHA_COURANT = re.compile(r"^Interface Courant Number mean: \S+ max: ([0-9.eE+-]+|nan|inf)")
RE_DELTAT = re.compile(r"^deltaT = ([0-9.eE+-]+)")
RE_EXEC = re.compile(r"^ExecutionTime = ([0-9.eE+-]+) s\s+ClockTime = ([0-9.eE+-]+) s")
RE_NAN = re.compile(r"\bnan\b|\b-?inf\b", re.IGNORECASE)
FATAL_MARKERS = ("FOAM FATAL ERROR", "FOAM FATAL IO ERROR", "sigFpe::sigHandler",
                 "Foam::error::printStack", "Segmentation fault")
COURANT_BLOWUP = 100.0   # maxCo is 1; a max Courant number above this is a blow-up


def env(case: Path | str | None = None) -> dict[str, str]:
    """Environment for an OpenFOAM call: WM_PROJECT_DIR set, PWD = the case directory."""
    e = dict(os.environ)
    e.setdefault("WM_PROJECT_DIR", PROJECT_DIR)
    if case is not None:
        e["PWD"] = str(Path(case).resolve())
    if hasattr(os, "geteuid") and os.geteuid() == 0:   # Open MPI refuses root otherwise
        e.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        e.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return e


def installed() -> bool:
    return shutil.which(SOLVER) is not None


def tool(case: Path, *args: str, log: str | None = None, timeout: float = 600.0,
         check: bool = True) -> subprocess.CompletedProcess:
    """Run an OpenFOAM utility in ``case``; with ``log`` the output also goes to ``case/log``.

    Raises :class:`foam_cases.errors.FoamError` with the last lines of output on failure.
    """
    from .errors import FoamError, relevant_lines
    if not installed():
        raise FoamError(INSTALL_HINT)
    case = Path(case).resolve()
    proc = subprocess.run(list(args), cwd=case, env=env(case), capture_output=True, text=True,
                          timeout=timeout)
    out = proc.stdout + proc.stderr
    if log:
        (case / log).write_text(out)
    if check and (proc.returncode != 0 or "FOAM FATAL" in out):
        raise FoamError(f"`{' '.join(args)}` failed in {case} (exit code {proc.returncode}):\n"
                        + relevant_lines(out))
    return proc


@lru_cache(maxsize=1)
def version() -> str:
    """The banner version, e.g. 'v1912 (patch=200626)', or '' when OpenFOAM is missing."""
    if not installed():
        return ""
    try:
        out = subprocess.run(["foamDictionary", "-help"], env=env(), capture_output=True,
                             text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return ""
    m = re.search(r"OpenFOAM-\S*\s*\((\d+)\)", out)
    p = re.search(r"patch=(\d+)", out)
    if not m:
        return "unknown"
    return f"v{m.group(1)}" + (f" (patch={p.group(1)})" if p else "")


# ----------------------------------------------------------------------------------------------
# boundary conditions by patch role (the names exist in v1912)
# ----------------------------------------------------------------------------------------------
def bc_wall() -> dict:
    return {"U": {"type": "noSlip"},
            "p_rgh": {"type": "fixedFluxPressure", "value": 0.0},
            "alpha.water": {"type": "zeroGradient"}}


def bc_atmosphere() -> dict:
    return {"U": {"type": "pressureInletOutletVelocity", "value": [0.0, 0.0, 0.0]},
            "p_rgh": {"type": "totalPressure", "p0": ("uniform", 0.0), "value": 0.0},
            "alpha.water": {"type": "inletOutlet", "inletValue": 0.0, "value": 0.0}}


def bc_outlet() -> dict:
    """Free outflow to the atmosphere: the static pressure p = 0 on the opening (prghPressure
    sets p_rgh = p - rho g.h from each face's rho), so water leaves as through an orifice or
    over a free overfall, as SPH removes the particles that cross it with nothing downstream to
    push back; nothing flows back in but air (inletOutlet)."""
    return {"U": {"type": "inletOutlet", "inletValue": [0.0, 0.0, 0.0], "value": [0.0, 0.0, 0.0]},
            "p_rgh": {"type": "prghPressure", "p": ("uniform", 0.0), "value": 0.0},
            "alpha.water": {"type": "inletOutlet", "inletValue": 0.0, "value": 0.0}}


def bc_inlet(alpha_faces, p0_faces) -> dict:
    """Constant-head inlet: alpha fixed per face (water below the held level), p_rgh a total
    pressure p0 per face (rho g level in the water, foam_cases.dictionaries.inlet_face_values),
    the velocity from the pressure (pressureInletOutletVelocity)."""
    return {"U": {"type": "pressureInletOutletVelocity", "value": [0.0, 0.0, 0.0]},
            "p_rgh": {"type": "totalPressure", "p0": _face_field(p0_faces), "value": p0_faces},
            "alpha.water": {"type": "fixedValue", "value": alpha_faces}}


def _face_field(values):
    """A per-face entry that foamlib does not know to be a field (p0): written ``uniform v``
    when all faces agree, else ``nonuniform (v0 v1 ...)``, which OpenFOAM's Field reads too."""
    values = [float(v) for v in values]
    if max(values) - min(values) <= 1e-12 * max(1.0, abs(max(values))):
        return ("uniform", values[0])
    return ("nonuniform", values)


def bc_empty() -> dict:
    return {"U": {"type": "empty"}, "p_rgh": {"type": "empty"}, "alpha.water": {"type": "empty"}}
