"""The benchmark's weak-scaling scene (bench/flume.toml, lengthened by bench/bench_sph.py): it
loads as any user scene does, and lengthening it grows the work at a near-constant wall share,
which is what makes its exponent a measure of the code and not of the particle mix."""
import importlib.util
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _bench():
    spec = importlib.util.spec_from_file_location("bench_sph", ROOT / "bench" / "bench_sph.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_weak_scaling_flume_keeps_its_wall_share():
    """At the shortest and longest of bench_sph.toml's lengths: 20 k and 320 k particles (within
    3 %, the counts the bench's defaults name), the fluid 16 times more (the column's length),
    and the wall particles' share within a factor of two (11 % and 6 %), where refining the
    dam break's tank at the same particle counts takes it from 32 % to 10 %."""
    from scenes import load_scene
    from sph.particles import make_particles
    from sph.effects.base import FLUID
    bench = _bench()
    lengths = bench.DEFAULTS["weak"]["lengths"]
    counts = []
    for length in (lengths[0], lengths[-1]):
        scene = load_scene(ROOT / bench.DEFAULTS["weak"]["scene"], preset="modern",
                           overrides=bench.flume_overrides(length))
        assert scene.geometry.domain.upper[0] == length
        pa = make_particles(scene)
        counts.append((pa.kind.size, int(np.count_nonzero(pa.kind == FLUID))))
    (n0, f0), (n1, f1) = counts
    assert abs(n0 / 20_000 - 1) < 0.03 and abs(n1 / 320_000 - 1) < 0.03, counts
    assert abs(f1 / f0 - lengths[-1] / lengths[0]) < 0.05 * lengths[-1] / lengths[0], counts
    share0, share1 = 1 - f0 / n0, 1 - f1 / n1
    assert share1 > share0 / 2, (share0, share1)
