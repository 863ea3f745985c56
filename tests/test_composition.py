"""Only the effects a scene names are compiled and evaluated; the run metadata lists them."""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap

PROBE = textwrap.dedent("""
    import json, sys
    from scenes import load_scene
    from sph.solver import Simulation
    scene = load_scene("hydrostatic_tank", overrides=["numerics.dx=0.02", "numerics.end_time=0.01"] + sys.argv[1:])
    sim = Simulation(scene)
    sim.run()
    effect_functions = ("pressure_gradient", "continuity", "monaghan", "morris", "fourtakas",
                        "molteni_colagrossi", "liu_repulsion", "gravity_force")

    # numba's own record of what it compiled: the typed variables of the loops the run used. An
    # effect body inlined at IR level brings its variables along, named <caller>_<callee>_v<n>...
    names = set()
    for loop in (sim.compiled.force_loop, sim.compiled.sink_loop, sim.compiled.summation_loop):
        for cres in loop.overloads.values():
            names.update(cres.type_annotation.typemap)
    def inlined(name):
        return any(f"_{name}_v" in v for v in names)
    print(json.dumps({"steps": sim.stats.steps, "effects": sim.effect_names(),
                      "compiled": sorted(k for k in effect_functions if inlined(k))}))
""")


def probe(*overrides):
    r = subprocess.run([sys.executable, "-c", PROBE, *overrides], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_disabled_effects_are_never_compiled_nor_evaluated():
    """The effect bodies are inlined into the composed loops at numba IR level, so the typed IR of
    the loops a run used (numba's record, not the composer's) holds the source lines of exactly the
    effects that were compiled; an absent one was never evaluated."""
    base = probe()
    assert base["steps"] > 0
    assert set(base["compiled"]) == {"pressure_gradient", "continuity", "monaghan", "fourtakas", "gravity_force"}
    no_visc = probe("effects.monaghan_viscosity=off")
    assert "monaghan" not in no_visc["compiled"] and "monaghan_viscosity" not in no_visc["effects"]
    swapped = probe("effects.fourtakas_diffusion=off", "effects.molteni_colagrossi_diffusion=on",
                    "effects.monaghan_viscosity=off", "effects.laminar_viscosity=on")
    assert {"molteni_colagrossi", "morris"} <= set(swapped["compiled"])
    assert not {"fourtakas", "monaghan", "liu_repulsion"} & set(swapped["compiled"])


def test_effect_variants_are_different_loops():
    """Two scenes whose effects share names but not functions (Monaghan with and without walls)
    must not share a compiled loop (the memo key is the structure, not the names)."""
    from scenes import load_scene
    from sph.solver import Simulation
    a = Simulation(load_scene("hydrostatic_tank", overrides=["numerics.dx=0.02"]))
    b = Simulation(load_scene("hydrostatic_tank", overrides=["numerics.dx=0.02",
                                                             "effects.monaghan_viscosity.with_walls=false"]))
    assert a.compiled is not b.compiled
    assert a.compiled.key != b.compiled.key
    assert a.effect_names() == b.effect_names()
