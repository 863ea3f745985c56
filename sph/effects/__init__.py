"""The physics catalogue: one module per effect; ``build_effects(scene)`` returns those a scene names."""
from __future__ import annotations

from .base import Effect
from .damping import calm_reach
from .density import continuity_density, summation_density
from .diffusion import fourtakas_diffusion, molteni_colagrossi_diffusion
from .gravity import gravity
from .inflow import constant_head_inflow
from .outlet import outlet
from .pressure import tait_eos
from .viscosity import laminar_viscosity, monaghan_viscosity
from .walls import dynamic_boundary, repulsive_wall

FACTORIES = {
    "tait_eos": tait_eos,
    "summation_density": summation_density,
    "continuity_density": continuity_density,
    "molteni_colagrossi_diffusion": molteni_colagrossi_diffusion,
    "fourtakas_diffusion": fourtakas_diffusion,
    "monaghan_viscosity": monaghan_viscosity,
    "laminar_viscosity": laminar_viscosity,
    "gravity": gravity,
    "repulsive_wall": repulsive_wall,
    "dynamic_boundary": dynamic_boundary,
    "outlet": outlet,
    "calm_reach": calm_reach,
    "constant_head_inflow": constant_head_inflow,
}


def build_effects(scene) -> tuple[Effect, ...]:
    """The effects the scene names, in the scene model's order. Nothing else is built."""
    return tuple(FACTORIES[name](getattr(scene.effects, name)) for name in scene.effects.enabled())


def catalogue() -> list[dict]:
    """Every available effect with its equation and reference (for docs and ``sphvof effects``)."""
    from scenes import model
    out = []
    for name, factory in FACTORIES.items():
        params_cls = model.Effects.__dataclass_fields__[name].type
        eff = factory(_default_params(name))
        out.append({"name": name, "summary": eff.summary, "reference": eff.reference,
                    "module": factory.__module__, "params": params_cls})
    return out


def _default_params(name):
    import typing

    from scenes import model
    hint = typing.get_type_hints(model.Effects)[name]
    cls = [a for a in typing.get_args(hint) if a is not type(None)][0]
    try:
        return cls()
    except TypeError:  # parameters without defaults (a zone's extent): the factory does not read them
        return None
