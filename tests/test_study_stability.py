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
