"""`sphvof study stability`: the quick subset runs in the default suite (about 1-2 min on 2
cores); the full suite under the `stability` marker."""
import json
import os

import pytest

from scenes import builtin_names
from sphvof.cli import main


def _suite(root, quick):
    os.environ.setdefault("NUMBA_NUM_THREADS", "2")
    args = ["study", "stability", "--cache", str(root / "cache"), "--out", str(root / "suite"), "--quiet"]
    assert main(args + (["--quick"] if quick else [])) == 0
    return {r["case"]: r for r in json.loads((root / "suite" / "stability.json").read_text())["rows"]}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    root = tmp_path_factory.mktemp("stab")
    return _suite(root, True), root


def test_quick_cases_pass(quick):
    rows, root = quick
    # every hard case meets its criteria at low resolution (the repulsive-wall comparison is a
    # measurement, asserted below; the sluice case is skipped until its scene is built in)
    for name, r in rows.items():
        if name.startswith("repulsive") or (name.startswith("sluice") and r["verdict"] == "SKIP"):
            continue
        assert r["verdict"] == "PASS", (name, r["checks"])
    assert (root / "suite" / "stability.md").is_file()
    assert (root / "suite" / "stability_series.png").stat().st_size > 10_000


def test_hydrostatic_energy_does_not_grow(quick):
    """Water at rest may only lose energy (bound 1e-4 M g H over 10 s, stability.py). Failed
    (+1.8e-4) until the Fourtakas step followed Tait at depth (sph/effects/diffusion.py)."""
    r = quick[0]["hydrostatic tank 10 s"]
    assert r["metrics"]["energy_growth"] <= 1e-4


def test_sluice_skipped_with_a_message_until_built_in(quick):
    r = quick[0]["sluice gate jet"]
    if "sluice_gate" in builtin_names():
        assert r["verdict"] in ("PASS", "FAIL") and r["criteria"]
    else:
        assert r["verdict"] == "SKIP" and "not a built-in scene yet" in r["note"]


def test_dt_far_above_limit_stops_with_a_diagnosis(quick):
    r = quick[0]["fixed dt = 20 x limit"]
    assert r["status"] == "unstable" and "unstable:" in r["note"]
    assert r["metrics"]["finite"] is True


def test_low_c0_is_warned(quick):
    r = quick[0]["c0 too low"]
    assert "compressibility error" in r["note"]
    assert r["metrics"]["max_speed"] / r["metrics"]["c0"] > 0.1


def test_repulsive_comparison_has_numbers(quick):
    m = quick[0]["repulsive wall n1=12,n2=4 vs 4,2"]["metrics"]
    for k in ("n1=12,n2=4", "n1=4,n2=2"):
        assert 0 < m[k]["bed_disorder"] < 1          # std(y)/dx of the first layer: below one spacing
        assert m[k]["bed_pressure_noise"] > 0
    assert m["n1=4,n2=2"]["status"] == "ok"


@pytest.mark.stability
def test_full_suite(tmp_path):
    rows = _suite(tmp_path, False)
    for name, r in rows.items():
        if r["verdict"] == "SKIP":
            continue
        assert r["verdict"] == "PASS", (name, r["checks"])


# ----------------------------------------------------------------------------------------------
# the dam-break sweep (cases with a grid in stability_cases.toml)
def _sweep(quick):
    from sphvof.study.stability import cases
    return [c for c in cases(quick) if c.extra.get("grid")]


def test_sweep_covers_heights_aspects_tanks_and_dx_levels():
    """Heights 0.1-0.6 m, H/W 0.5-2, two or more tank lengths per aspect, at least four dx per
    geometry with some that do not divide the column, each run to past the estimated second
    impact (end_time above (2 L - W) / (2 sqrt(g H)), the shallow-water estimate)."""
    import math
    full = _sweep(False)
    geo = {}
    for c in full:
        g = c.extra["grid"]
        geo.setdefault((g["W"], g["H"], g["L"]), []).append(g["dx"])
        assert c.kind == "sph" and c.extra["surge_section"] == "column"
        assert g["end_time"] > (2 * g["L"] - g["W"]) / (2 * math.sqrt(9.81 * g["H"]))
        sc = c.specs[0].resolved()
        assert sc.numerics.end_time == g["end_time"] and sc.numerics.dx == g["dx"]
        assert sc.geometry.water[0].polygon[2] == (g["W"], g["H"])
        assert sc.geometry.domain.upper == (g["L"], g["wall"])
    hs = {h for _, h, _ in geo}
    aspects = {round(h / w, 6) for w, h, _ in geo}
    assert min(hs) <= 0.1 and max(hs) >= 0.6 and len(hs) >= 3
    assert {0.5, 1.0, 2.0} <= aspects
    for a in aspects:
        assert len({round(L / w, 6) for w, h, L in geo if round(h / w, 6) == a}) >= 2, a
    for (w, h, _), dxs in geo.items():
        assert len(set(dxs)) >= 4
        frac = [min(abs(v / dx - round(v / dx)) for v in (w, h)) for dx in dxs]
        assert max(frac) > 0.05, (w, h, dxs)       # a dx that leaves a partial row out
    quick = _sweep(True)
    assert 2 <= len(quick) <= 4


def test_sweep_grid_is_checked(tmp_path):
    from scenes import SceneError
    from sphvof.study.stability import cases
    base = ('[[case]]\nname = "s {W:g} {dx_mm:g}"\nkind = "sph"\nwhat = "{W:g}"\ncollapse_factor = 2.3\n'
            'surge_factor = 3.6\nwall_factor = 5.0\nsurge_section = "column"\n'
            '[[case.runs]]\nscene = "dam_break"\nset = ["numerics.end_time={end_time}"]\n')
    f = tmp_path / "c.toml"
    f.write_text(base.replace('surge_section', 'grid = [{ W = 0.1, H = 0.1, L = 0.3, dx = { full = [0.02, 0.013] } }]\n'
                              'surge_section'))
    cs = cases(False, path=f)
    assert [c.name for c in cs] == ["s 0.1 20", "s 0.1 13"] and cases(True, path=f) == []
    assert cs[1].specs[0].resolved().numerics.end_time == cs[1].extra["grid"]["end_time"]
    for bad in ('grid = [{ W = 0.1, H = 0.1, dx = 0.01 }]', 'grid = [{ W = 0.4, H = 0.1, L = 0.3, dx = 0.01 }]'):
        f.write_text(base.replace('surge_section', bad + '\nsurge_section'))
        with pytest.raises(SceneError, match="grid"):
            cases(False, path=f)
    f.write_text(base.replace('surge_factor = 3.6', '').replace(
        'surge_section', 'grid = [{ W = 0.1, H = 0.1, L = 0.3, dx = 0.02 }]\nsurge_section'))
    with pytest.raises(SceneError, match="surge_factor"):
        cases(False, path=f)


def test_surge_return_from_the_left_section(tmp_path):
    import math
    from sphvof.study.stability import surge_return
    rows = ["t,section,x,depth,mean_u,max_u,q"]
    depth = [0.3, 0.25, 0.2, 0.15, 0.12, 0.11, 0.115, 0.13, 0.2]     # drains, then the surge is back
    for k, d in enumerate(depth):
        rows += [f"{0.1 * k:g},column,0.004,{d},0,0,0", f"{0.1 * k:g},edge,0.3,0.9,0,0,0"]
    (tmp_path / "sections.csv").write_text("\n".join(rows) + "\n")
    assert surge_return(tmp_path, "column", 0.3) == pytest.approx(0.7)     # 0.13 - 0.11 > 0.05 x 0.3
    assert math.isnan(surge_return(tmp_path, "edge", 0.3))
    assert math.isnan(surge_return(tmp_path / "none", "column", 0.3))


def test_quick_sweep_reaches_the_second_impact(quick):
    rows, root = quick
    sweep = [r for name, r in rows.items() if name.startswith("dam break sweep")]
    assert len(sweep) >= 2
    for r in sweep:
        m = r["metrics"]
        assert r["verdict"] == "PASS", (r["case"], r["checks"])
        assert m["surge_return_t"] <= m["t_end"] and m["penetrations"] == 0
    assert "## Dam-break sweep" in (root / "suite" / "stability.md").read_text()


def test_water_at_rest_stays_at_rest_at_a_dx_that_does_not_divide_the_tank(quick):
    """0.4 x 0.2 m at dx = 6.6 mm (60.6 x 30.3 spacings): max |v| within 2 % of sqrt(g H).
    With the lattice laid from the left wall at spacing dx it left 1.1 dx at the right wall,
    and the water reached 0.18 m/s (13 % of sqrt(g H)) falling into it."""
    r = quick[0]["hydrostatic tank at rest, dx not dividing"]
    crit = {c["criterion"]: c for c in r["criteria"]}
    assert crit["water at rest: max |v| / sqrt(g H)"]["pass"], r["checks"]
    assert r["verdict"] == "PASS"
