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
    from sph.effects import density, diffusion, pressure, viscosity, walls
    from sph.effects.gravity import gravity_force
    scene = load_scene("hydrostatic_tank", overrides=["numerics.dx=0.02", "numerics.end_time=0.01"] + sys.argv[1:])
    sim = Simulation(scene)
    sim.run()
    fns = {"pressure_gradient": pressure.pressure_gradient, "continuity": density.continuity,
           "monaghan": viscosity.monaghan, "morris": viscosity.morris,
           "fourtakas": diffusion.fourtakas, "molteni_colagrossi": diffusion.molteni_colagrossi,
           "liu_repulsion": walls.liu_repulsion, "gravity_force": gravity_force}
    print(json.dumps({"steps": sim.stats.steps, "effects": sim.effect_names(),
                      "compiled": sorted(k for k, f in fns.items() if f.signatures)}))
""")


def probe(*overrides):
    r = subprocess.run([sys.executable, "-c", PROBE, *overrides], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_disabled_effects_are_never_compiled_nor_evaluated():
    """In a fresh process a pair function's dispatcher gains a signature only when a composed
    loop calls it (compiled or loaded from numba's cache), so an absent one was never evaluated."""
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
