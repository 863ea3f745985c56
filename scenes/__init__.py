"""The scene contract shared by the SPH solver, the interFoam case writer and the comparison."""
from .loader import SceneError, builtin_names, load_scene, scene_from_dict, scene_hash, scene_to_dict
from .model import *  # noqa: F401,F403
from .provenance import code_version

__all__ = ["SceneError", "builtin_names", "load_scene", "scene_from_dict", "scene_hash",
           "scene_to_dict", "code_version"]
