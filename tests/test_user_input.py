"""A user's files are never lost and every bad input gets one clear message: the reproducers of
a user's mistakes, each through the command line (in process: a new interpreter per case would
compile the solver each time)."""
from __future__ import annotations

import contextlib
import io
import json
import time
from pathlib import Path

import pytest

from scenes import SceneError, load_scene
from scenes.provenance import MARKER
from sphvof import cli

QUICK = ["--set", "numerics.dx=0.01", "--set", "numerics.end_time=0.02", "--set", "outputs.interval=0.01",
         "--quiet"]


def sphvof(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main(list(args))
    return rc, out.getvalue(), err.getvalue()


def one_error(err: str, *words: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("sphvof: error: "), err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


# ----------------------------------------------------------------------------------------------
# output folders are owned
# ----------------------------------------------------------------------------------------------
def test_out_onto_a_users_folder_is_refused_and_the_folder_kept(tmp_path):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "keep.txt").write_text("thesis draft")
    for args in (["run", "dam_break", *QUICK], ["foam", "write", "dam_break", "--cell", "0.02"]):
        t0 = time.perf_counter()
        rc, _, err = sphvof(*args, "--out", str(user))
        assert rc == 2
        one_error(err, "--out", str(user), "keep.txt", "--force")
        assert time.perf_counter() - t0 < 5, "refused before the run, not after it"
        assert (user / "keep.txt").read_text() == "thesis draft"
        assert sorted(p.name for p in user.iterdir()) == ["keep.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"], "no temporary folder left beside it"


def test_out_onto_a_file_is_refused(tmp_path):
    f = tmp_path / "notes.txt"
    f.write_text("keep me")
    rc, _, err = sphvof("run", "dam_break", *QUICK, "--out", str(f))
    assert rc == 2
    one_error(err, "is a file")
    assert f.read_text() == "keep me"
    rc, _, err = sphvof("run", "dam_break", *QUICK, "--out", str(f / "sub"))
    assert rc == 2
    one_error(err, "cannot write")


def test_out_dot_and_relative_paths_work_and_sphvof_folders_are_replaced(tmp_path, monkeypatch):
    here = tmp_path / "work"
    here.mkdir()
    monkeypatch.chdir(here)
    rc, _, err = sphvof("run", "dam_break", *QUICK, "--out", ".")
    assert rc == 0, err
    assert (here / "meta.json").is_file() and (here / MARKER).is_file()
    assert Path.cwd() == here and (Path(".") / "meta.json").is_file(), "the shell's folder is still there"
    first = json.loads((here / "meta.json").read_text())["wall_seconds"]
    # a folder sphvof wrote is replaced whole, atomically; a relative path lands below the cwd
    rc, _, err = sphvof("run", "dam_break", *QUICK, "--out", ".")
    assert rc == 0, err
    assert json.loads((here / "meta.json").read_text())["wall_seconds"] != first
    rc, _, err = sphvof("run", "dam_break", *QUICK, "--out", "sub/run")
    assert rc == 0, err
    assert (here / "sub" / "run" / "meta.json").is_file()
    assert not [p for p in here.iterdir() if p.name.startswith(".") and p.name != MARKER]


def test_force_replaces_a_users_folder(tmp_path):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "old.txt").write_text("x")
    rc, _, err = sphvof("run", "dam_break", *QUICK, "--out", str(user), "--force")
    assert rc == 0, err
    assert (user / "meta.json").is_file() and not (user / "old.txt").exists()


@pytest.mark.parametrize("name", ["../../x", "/abs/path", "a b", "", "x/y", "." * 3, "é"])
def test_scene_names_are_identifiers(name):
    with pytest.raises(SceneError, match=r"^name: .* is not an identifier"):
        load_scene("dam_break", overrides=[f"name={json.dumps(name)}"])


def test_a_scene_name_cannot_place_output_outside_the_chosen_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    victim = tmp_path.parent / "x"
    rc, _, err = sphvof("run", "dam_break", *QUICK, "--set", 'name="../../x"')
    assert rc == 2
    one_error(err, "name", "identifier")
    assert not victim.exists() and not (tmp_path / "runs").exists()


# ----------------------------------------------------------------------------------------------
# bad input: one line naming the key, exit 2, in seconds
# ----------------------------------------------------------------------------------------------
CASES = {
    # reproducer: (arguments after `check dam_break`, words the message must hold)
    "g = [0, 0]": (["--set", "fluid.g=[0.0,0.0]"], ["numerics.reference_speed", "fluid.g"]),
    "huge wall coordinates": (["--set", "geometry.walls.0.start=[0.0,1e300]"], ["geometry.walls[0]", "1e+300"]),
    "self-intersecting polygon": (["--set", "geometry.water.0.polygon=[[0.0,0.0],[0.1,0.1],[0.1,0.0],[0.0,0.05]]"],
                                  ["geometry.water[0].polygon", "not simple"]),
    "dx = 1e-6 (a hang)": (["--set", "numerics.dx=1e-6"], ["numerics.dx", "particles", "2,000,000"]),
    "no fluid at dx = 0.3": (["--set", "numerics.dx=0.3"], ["numerics.dx", "too coarse"]),
    "walls 10 km outside": (["--set", "geometry.walls.0.start=[-1e4,1.6]"], ["geometry.walls[0]", "within"]),
    "container deleted": (["--set", "geometry.walls=[]"], ["geometry.walls", "flow out", "--force"]),
    "a wall with a gap": (["--set", "geometry.walls.0.segments=[{to=[0.0,0.0]},{to=[0.3,0.0]}]"],
                          ["geometry.walls", "flow out"]),
    "end_time = 1e300": (["--set", "numerics.end_time=1e300"], ["numerics.end_time", "steps", "10,000,000"]),
    "g = 1e300": (["--set", "fluid.g=[0.0,-1e300]"], ["fluid.g", "1000"]),
    "dt = 0.5 s": (["--set", "numerics.dt_mode=fixed", "--set", "numerics.dt=0.5"],
                   ["numerics.dt", "stability limit"]),
    "a huge domain": (["--set", "geometry.domain.upper=[1e3,1e3]", "--set", "geometry.openings=[]"],
                      ["numerics.dx", "MB"]),
    "an opening off the box": (["--set", "geometry.domain.upper=[1e3,1e3]"],
                               ["geometry.openings[0]", "not on a side"]),
    "preset unknown": (["--preset", "nope"], ["--preset", "'nope'", "modern"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_gets_one_line_naming_the_key(case):
    args, words = CASES[case]
    t0 = time.perf_counter()
    rc, _, err = sphvof("check", "dam_break", *args)
    assert rc == 2, (case, err)
    one_error(err, *words)
    assert time.perf_counter() - t0 < 5


def test_a_baffle_a_million_metres_tall_is_refused_in_seconds():
    t0 = time.perf_counter()
    rc, _, err = sphvof("check", "sluice_gate", "--set", "geometry.baffles.0.top=1e6")
    assert rc == 2
    one_error(err, "geometry.baffles[0].top")
    assert time.perf_counter() - t0 < 5


def test_files_that_are_not_a_scene(tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b'name = "caf\xe9"\n')
    rc, _, err = sphvof("check", str(bad))
    assert rc == 2
    one_error(err, "not UTF-8", "0xe9")
    src = Path(__file__).resolve().parent.parent / "scenes" / "builtin" / "dam_break.toml"
    text = src.read_text()
    preset_not_table = tmp_path / "preset.toml"
    preset_not_table.write_text(text.split("[presets.", 1)[0].replace('default_preset = "modern"',
                                                                     'default_preset = "modern"\npresets = 3'))
    rc, _, err = sphvof("check", str(preset_not_table))
    assert rc == 2
    one_error(err, "presets", "not a table")
    preset_value = tmp_path / "preset_value.toml"
    preset_value.write_text(text.split("[presets.", 1)[0] + "[presets]\nmodern = 3\n")
    rc, _, err = sphvof("check", str(preset_value))
    assert rc == 2
    one_error(err, "presets.modern", "not a table")


def test_force_lets_a_deliberate_user_through():
    """--force passes water the walls do not hold; a sensor left on a deleted wall is another
    mistake, which it does not pass (there is no face to sample)."""
    rc, out, err = sphvof("check", "dam_break", "--set", "geometry.walls=[]", "--set", "outputs.sensors=[]",
                          "--force")
    assert rc == 0, err
    assert "cost limits" in out
    rc, out, err = sphvof("check", "dam_break", "--set", "geometry.walls=[]", "--force")
    assert rc != 0 and "outputs.sensors[0].point" in one_error(err)


def test_run_time_warnings_are_printed_and_stored(tmp_path):
    """A c0 below 10 x the flow speed: the set-up warning and the measured density deviation
    reach stderr, not only meta.json."""
    out = tmp_path / "soft"
    rc, _, err = sphvof("run", "dam_break", *QUICK, "--set", "numerics.c0_factor=2", "--out", str(out))
    assert rc == 0, err
    meta = json.loads((out / "meta.json").read_text())
    assert meta["warnings"], "a c0 of 2 x the reference speed warns"
    printed = [ln for ln in err.splitlines() if ln.startswith("sphvof: warning: ")]
    assert [ln.removeprefix("sphvof: warning: ") for ln in printed] == meta["warnings"]
    assert any("c0" in w for w in meta["warnings"])


def test_an_immutable_output_folder_is_refused_before_the_run(tmp_path):
    """A folder that cannot be replaced (chattr +i; permissions do not stop root) is found out
    before the run, not by a PermissionError after it."""
    import shutil
    import subprocess
    target = tmp_path / "locked"
    target.mkdir()
    if shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(target)],
                                                        capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available on this file system")
    try:
        t0 = time.perf_counter()
        rc, _, err = sphvof("run", "dam_break", *QUICK, "--out", str(target))
        assert rc == 2
        one_error(err, "--out", "cannot write", "Operation not permitted")
        assert time.perf_counter() - t0 < 5
    finally:
        subprocess.run(["chattr", "-i", str(target)], check=True)


def test_running_a_users_own_case_keeps_its_results(tmp_path):
    """`sphvof foam run CASE` clears an earlier run's results first: in a case sphvof did not
    write they are the user's, and the run is refused before anything is touched."""
    case = tmp_path / "mycase"
    (case / "system").mkdir(parents=True)
    (case / "system" / "controlDict").write_text("FoamFile { version 2.0; format ascii; class dictionary; "
                                                 "object controlDict; }\nendTime 1;\n")
    (case / "0.5").mkdir()
    (case / "0.5" / "U").write_text("my result")
    rc, _, err = sphvof("foam", "run", str(case))
    assert rc == 2
    one_error(err, "CASE", "0.5", "--force")
    assert (case / "0.5" / "U").read_text() == "my result"
