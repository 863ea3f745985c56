"""interFoam (VOF) cases for sphvof scenes: write, mesh, run, read.

Public interface (used by the command line and by compare):

- :func:`write_case`, :func:`default_cell`: a standard OpenFOAM case directory from a scene;
- :func:`run_case`: serial or MPI run with progress, failure detection and ``meta.json``;
- :func:`doctor`: the state of every external piece;
- :func:`read_fields`, :func:`output_times`, :func:`front_and_height`, :func:`to_vtk`: results.
"""
from .case import default_cell, write_case
from .errors import FoamError, MeshError
from .reader import front_and_height, output_times, read_fields, to_vtk, water_balance, water_volume
from .runner import run_case
from .selfcheck import doctor


def run_scene(scene, out, cell: float | None = None, np: int | None = None, quiet: bool = False,
              force: bool = False) -> dict:
    """Write the case of ``scene`` to ``out`` and run it (``sphvof run SCENE --solver foam``);
    ``np`` None: the free cores (:func:`foam_cases.runner.free_cores`)."""
    return run_case(write_case(scene, out, cell, force=force), np=np, quiet=quiet)


def is_case(path) -> bool:
    """True for an OpenFOAM case directory (``sphvof foam run CASE|SCENE`` tells them apart)."""
    from pathlib import Path
    return (Path(path) / "system" / "controlDict").is_file()

__all__ = ["FoamError", "MeshError", "default_cell", "doctor", "front_and_height", "is_case",
           "output_times", "read_fields", "run_case", "run_scene", "to_vtk", "water_balance",
           "water_volume", "write_case"]
