"""The documentation site: a strict build, the generated references, the gallery, and the pages
rendered in headless Chromium (images load, equations typeset, nothing fetched from elsewhere).

The site is built once per module by ``sphvof docs`` (a few seconds: no simulation runs in the
build). The quick regeneration of the hydrostatic tank is one coarse SPH run (about 30 s, most
of it numba compiling the loop).
"""
from __future__ import annotations

import dataclasses
import html
import inspect
import json
import re
import shutil
import subprocess
import tempfile
import time
import tomllib
from pathlib import Path

import pytest

from sphvof.docs import DOCS, BuildFailed, build, page_problems
from sphvof.docs import gallery, reference

# myst-parser's reference resolver uses an attribute Sphinx 9 deprecates: not ours to fix
pytestmark = pytest.mark.filterwarnings("ignore:.*is deprecated. Check CHANGES for Sphinx API:PendingDeprecationWarning")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
BUILD_SECONDS: dict[str, float] = {}


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    from sphvof.cli import main
    out = tmp_path_factory.mktemp("docs") / "site"
    t0 = time.perf_counter()
    assert main(["docs", "--out", str(out), "--quiet"]) == 0
    BUILD_SECONDS["site"] = time.perf_counter() - t0
    return out


def _page(site: Path, docname: str) -> str:
    return (site / f"{docname}.html").read_text()


def _section(page: str, anchor: str) -> str:
    """The HTML of the section whose id (or a target inside its start) is ``anchor``."""
    m = re.search(rf'<section id="{re.escape(anchor)}">(.*?)</section>', page, re.S)
    if m is None:   # MyST puts an explicit target's id on a span before the heading
        m = re.search(rf'<section id="[^"]*">\s*<span id="{re.escape(anchor)}"></span>(.*?)</section>',
                      page, re.S)
    assert m is not None, f"no section {anchor!r}"
    return m.group(1)


def _text(fragment: str) -> str:
    return html.unescape(re.sub(r"<[^>]+>", "", fragment))


# ----------------------------------------------------------------------------------------------
# the build
# ----------------------------------------------------------------------------------------------
PAGES = ["index", "getting_started", "tutorials/dam_break", "tutorials/sluice_gate", "tutorials/own_scene",
         "scenes", "reference/scene", "reference/physics", "sph", "foam", "compare", "studies", "sluice",
         "gallery/index"] + [f"gallery/{c.name}" for c in gallery.CASES]


def test_site_builds_strictly_with_every_page(site):
    assert BUILD_SECONDS["site"] < 60, BUILD_SECONDS
    for doc in PAGES:
        assert (site / f"{doc}.html").is_file(), doc
    index = _page(site, "index")
    for doc in PAGES[1:14]:
        assert f'href="{doc}.html"' in index, doc        # in the navigation
    assert json.loads((site / ".sphvof-run").read_text())["kind"] == "docs"


def test_nothing_is_fetched_from_elsewhere(site):
    assert (site / "_static" / "mathjax" / "tex-chtml.js").is_file()
    for f in site.rglob("*.html"):
        text = f.read_text()
        for tag in re.findall(r"<(?:script|img|link|iframe|source)\b[^>]*>", text):
            assert not re.search(r'\b(?:src|href)="(?:https?:)?//', tag) or 'rel="' in tag and \
                not re.search(r'rel="(?:stylesheet|preload|icon|modulepreload)"', tag), (f, tag)
    physics = _page(site, "reference/physics")
    assert '<script defer="defer" src="../_static/mathjax/tex-chtml.js"></script>' in physics


def test_strict_build_fails_on_a_warning(tmp_path, monkeypatch):
    """-W: an unknown marker, a gallery page without a case, an effect without its LaTeX form
    each fail the build, with a message naming it."""
    src = tmp_path / "docs"
    shutil.copytree(DOCS, src)
    (src / "getting_started.md").write_text((src / "getting_started.md").read_text()
                                            + "\n<!-- sphvof:no-such-marker -->\n")
    (src / "gallery" / "not_a_case.md").write_text("<!-- sphvof:gallery not_a_case -->\n")
    import sph.effects
    full = sph.effects.catalogue()
    monkeypatch.setattr(sph.effects, "catalogue",
                        lambda: [dict(e, equation="") if e["name"] == "gravity" else e for e in full])
    with pytest.raises(BuildFailed) as err:
        build(tmp_path / "site", src=src, quiet=True)
    text = str(err.value)
    assert "unknown marker '<!-- sphvof:no-such-marker -->'" in text
    assert "gallery/not_a_case.md names no case" in text
    assert "effects without a LaTeX form of their equation (Effect.equation): ['gravity']" in text
    assert not (tmp_path / "site").exists()                  # nothing half written


# ----------------------------------------------------------------------------------------------
# the scene reference
# ----------------------------------------------------------------------------------------------
def _model_dataclasses() -> list[type]:
    """The scene's tables: scenes/model.py's dataclasses, the Effects table assembled from the
    effect modules, and each effect's parameters."""
    from scenes import model
    from sph.effects import declarations
    own = [c for _, c in inspect.getmembers(model, dataclasses.is_dataclass)
           if inspect.isclass(c) and c.__module__ == model.__name__]
    return list(dict.fromkeys(own + [model.Effects] + [d.params for d in declarations()]))


def test_scene_reference_lists_every_table_and_field(site):
    page = _page(site, "reference/scene")
    classes = _model_dataclasses()
    named = {"Scene", "Geometry", "Wall", "LineTo", "ArcTo", "WaterRegion", "Baffle", "RadialGate",
             "Opening", "Domain", "Fluid", "Effects", "Numerics", "Probe", "Section", "Front",
             "Outputs", "Reference", "TaitEOSParams", "MonaghanViscosityParams", "RepulsiveWallParams"}
    assert named <= {c.__name__ for c in classes}
    where = dict(reference.scene_tables())
    assert set(where) == set(classes), "a dataclass of scenes/model.py is not reachable from Scene"
    for cls in classes:
        section = _section(page, f"table-{cls.__name__.lower()}")
        rows = {_row_key(r): r for r in re.findall(r"<tr[^>]*>(.*?)</tr>", section, re.S)}
        for f in dataclasses.fields(cls):
            keys = [reference._key(loc) + f.name for loc in where[cls]]
            row = rows.get(", ".join(keys))
            assert row is not None, f"{cls.__name__}.{f.name}: no row for {keys}"
            cells = [_text(c).strip() for c in re.findall(r"<td[^>]*>(.*?)</td>", row, re.S)]
            meta = f.metadata
            assert cells[2] == meta.get("unit", ""), (cls.__name__, f.name, cells)
            assert cells[3] == reference.range_text(meta), (cls.__name__, f.name, cells)
            assert cells[5] == " ".join(meta.get("doc", "").replace("`", "").split()), (cls.__name__, f.name, cells)
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                assert cells[4] == "required"
    # spot checks of the rendering itself
    numerics = _text(_section(page, "table-numerics"))
    assert "numerics.dx" in numerics and "(0, inf)" in numerics and "initial fluid particle spacing" in numerics
    assert "geometry.walls.N.segments.M.center" in _text(_section(page, "table-arcto"))
    assert "effects.molteni_colagrossi_diffusion.delta, effects.fourtakas_diffusion.delta" in \
        _text(_section(page, "table-densitydiffusionparams"))


def _row_key(row: str) -> str:
    first = re.search(r"<td[^>]*>(.*?)</td>", row, re.S)
    return _text(first.group(1)) if first else ""


# ----------------------------------------------------------------------------------------------
# the physics reference
# ----------------------------------------------------------------------------------------------
def test_every_effect_has_a_latex_form():
    missing = reference.check_equations()
    assert missing == [], f"declare the LaTeX form of {missing} (Effect.equation)"
    from sph.effects import catalogue
    cat = catalogue()
    fake = cat + [dict(cat[0], name="new_effect", equation=" ")]
    assert reference.check_equations(fake) == ["new_effect"]
    with pytest.raises(ValueError, match="new_effect"):
        reference.physics_reference(fake)


def test_physics_reference_has_each_effect_with_equation_doi_and_parameters(site):
    from sph.effects import catalogue
    page = _page(site, "reference/physics")
    for e in catalogue():
        section = _section(page, f"effect-{e['name'].replace('_', '-')}")
        assert 'class="math notranslate nohighlight"' in section, e["name"]
        for doi in re.findall(r"doi:(10\.\d{4,9}/[^\s;,]+)", e["reference"]):
            assert f'href="https://doi.org/{html.escape(doi)}"' in section, (e["name"], doi)
        text = _text(section)
        assert e["summary"] in " ".join(text.split()), e["name"]
        for f in dataclasses.fields(e["params"]):
            assert f"effects.{e['name']}.{f.name}" in text, (e["name"], f.name)
            if f.metadata.get("unit"):
                assert f.metadata["unit"] in text


# ----------------------------------------------------------------------------------------------
# the gallery
# ----------------------------------------------------------------------------------------------
def test_gallery_registry_and_pages_agree(tmp_path):
    assert page_problems(DOCS) == []
    assert len({c.name for c in gallery.CASES}) == len(gallery.CASES) == 9
    src = tmp_path / "docs"
    shutil.copytree(DOCS, src)
    (src / "gallery" / "cost_study.md").unlink()
    (src / "gallery" / "extra.md").write_text("<!-- sphvof:gallery extra -->\n")
    (src / "gallery" / "sluice_gate.md").write_text("# no marker\n")
    problems = page_problems(src)
    assert any("'cost_study' has no page" in p for p in problems)
    assert any("gallery/extra.md names no case" in p for p in problems)
    assert any("gallery/sluice_gate.md does not hold" in p for p in problems)


def test_gallery_pages_show_their_data_or_say_what_is_missing(site):
    index = _text(_page(site, "gallery/index"))
    for case in gallery.CASES:
        page = _page(site, f"gallery/{case.name}")
        data = gallery.read_numbers(DOCS / "gallery" / case.name)
        assert case.title in _text(page).replace("¶", "")
        if data is None:
            assert "Not yet generated: run" in _text(page) and case.command in _text(page), case.name
            assert "<img" not in page.split('<article')[1], case.name   # no placeholder image
        else:
            for f in data["figures"]:
                assert re.search(rf'<img[^>]+src="\.\./_images/{re.escape(f["file"])}"', page), f
            for t in data["tables"]:
                for row in t["rows"]:
                    for cell in row:
                        assert " ".join(str(cell).split()) in " ".join(_text(page).split()), cell
            for key in ("command", "code_version", "date"):
                assert data[key] in _text(page), key
        assert case.title in index


def test_committed_gallery_data_is_valid():
    committed = [c for c in gallery.CASES if (DOCS / "gallery" / c.name).exists()]
    assert "hydrostatic_tank" in {c.name for c in committed}
    for case in committed:
        data = gallery.read_numbers(DOCS / "gallery" / case.name)
        assert data is not None and data["case"] == case.name
        assert not data["quick"], f"{case.name}: committed numbers are from a --quick run"
        assert re.fullmatch(r"\d{4}-\d\d-\d\d", data["date"])
        assert ".dirty" not in data["code_version"], f"{case.name}: made from uncommitted code"
        files = {p.name for p in (DOCS / "gallery" / case.name).iterdir()}
        assert files == {gallery.NUMBERS} | {f["file"] for f in data["figures"]}, files
        for f in data["figures"]:
            assert (DOCS / "gallery" / case.name / f["file"]).stat().st_size < 300_000


def _numbers(folder: Path, **change) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    folder.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1])
    fig.savefig(folder / "line.png")
    plt.close(fig)
    data = {"schema": 1, "case": "hydrostatic_tank", "command": "sphvof docs --gallery hydrostatic_tank",
            "date": "2026-01-02", "code_version": "0.1.0+gabc1234", "quick": False,
            "resolution": "dx = 5 mm", "runs": [{"label": "SPH", "command": "sphvof run x",
                                                  "code_version": "0.1.0+gabc1234", "date": "2026-01-02",
                                                  "status": "ok", "wall_seconds": 1.0}],
            "tables": [{"caption": "numbers", "columns": ["a", "b"], "rows": [["x | y", "1.5 %"]]}],
            "figures": [{"file": "line.png", "caption": "a line"}], "notes": ["a note"]}
    data.update(change)
    (folder / gallery.NUMBERS).write_text(json.dumps(data))


def test_gallery_page_renders_its_data_and_refuses_bad_data(tmp_path):
    case = gallery.BY_NAME["hydrostatic_tank"]
    text = gallery.page(case, tmp_path)
    assert "Not yet generated: run `sphvof docs --gallery hydrostatic_tank`" in text
    assert "```{figure}" not in text
    _numbers(tmp_path / case.name)
    text = gallery.page(case, tmp_path)
    assert "```{figure} hydrostatic_tank/line.png" in text and "| x \\| y | 1.5 % |" in text
    assert "`0.1.0+gabc1234`" in text and "2026-01-02" in text and "- a note" in text
    assert "Not yet generated" not in text
    for bad, why in [({"figures": [{"file": "missing.png", "caption": ""}]}, "figures\\[0\\]"),
                     ({"date": None}, "'date'"), ({"schema": 2}, "schema 2"),
                     ({"tables": [{"columns": ["a"], "rows": [["1", "2"]]}]}, "tables\\[0\\]")]:
        shutil.rmtree(tmp_path / case.name)
        _numbers(tmp_path / case.name, **bad)
        with pytest.raises(gallery.GalleryError, match=why):
            gallery.page(case, tmp_path)


def test_regenerate_refuses_a_folder_that_is_not_the_gallerys(tmp_path):
    (tmp_path / "hydrostatic_tank").mkdir()
    (tmp_path / "hydrostatic_tank" / "mine.txt").write_text("x")
    with pytest.raises(gallery.GalleryError, match="not a gallery folder"):
        gallery.regenerate(gallery.BY_NAME["hydrostatic_tank"], tmp_path, quick=True, runs=tmp_path / "runs")
    manual = dataclasses.replace(gallery.BY_NAME["dam_break"], regenerate=None)
    with pytest.raises(gallery.GalleryError, match="not automated yet; run `sphvof compare dam_break`"):
        gallery.regenerate(manual, tmp_path)
    assert (tmp_path / "hydrostatic_tank" / "mine.txt").is_file()


def test_every_case_is_regenerated():
    assert all(c.automated for c in gallery.CASES), [c.name for c in gallery.CASES if not c.automated]


def test_malformed_case_arguments_are_refused(tmp_path):
    text = (DOCS / "gallery" / "cases.toml").read_text()
    for bad, why in [('quick_args = { levels = 3, options = false }', None),
                     ('quick_args = { level = 3 }', r"case\[5\]\.quick_args\.level: not an argument of cost_study; "
                                                    r"allowed: levels, options"),
                     ('quick_args = { levels = 3, overrides = [] }', r"quick_args\.overrides: not an argument"),
                     ('quick_args = 3', r"quick_args: 3; allowed: a table")]:
        path = tmp_path / "cases.toml"
        path.write_text(text.replace('quick_args = { levels = 3, options = false }', bad))
        if why is None:
            assert [c.name for c in gallery.read_cases(path)] == [c.name for c in gallery.CASES]
        else:
            with pytest.raises(gallery.GalleryError, match=why):
                gallery.read_cases(path)
    path.write_text(text.replace('quick = ["numerics.dx=0.01", "numerics.end_time=1.0"]', 'quick = ["dx"]'))
    with pytest.raises(gallery.GalleryError, match=r"case\[1\]\.quick: \['dx'\]; allowed: a list of KEY=VALUE"):
        gallery.read_cases(path)


def test_quick_regeneration_of_the_papers_fig1(tmp_path):
    """A regenerated case made by a docs example (docs/examples/repulsive_force_fig1.py): its
    figure, the force table of both exponent pairs, and the page that shows them."""
    case = gallery.BY_NAME["paper_fig1"]
    data = gallery.regenerate(case, tmp_path, quick=True)
    assert data["quick"] and data["command"] == "sphvof docs --gallery paper_fig1 --quick"
    assert [f["file"] for f in data["figures"]] == ["repulsive_force.png"]
    rows = {r[0]: r[1:] for r in data["tables"][0]["rows"]}
    assert rows["0.6"] == ["4.938", "451.7"]            # D [(1/0.6)^n1 - (1/0.6)^n2]
    assert rows["1"] == ["0", "0"] and rows["1.1"] == ["0", "0"]     # nothing from r0 on
    text = gallery.page(case, tmp_path)
    assert "```{figure} paper_fig1/repulsive_force.png" in text and "| 0.6 | 4.938 | 451.7 |" in text


def test_quick_regeneration_of_the_hydrostatic_tank(tmp_path):
    """The pattern of a regenerated case: a coarse SPH run (cached), its figures and numbers.
    One thread: 1 200 particles gain nothing from two, and on a busy machine two threads of
    prange wait for each other (27 s against 2 min measured)."""
    import numba
    said: list[str] = []
    case = gallery.BY_NAME["hydrostatic_tank"]
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        data = gallery.regenerate(case, tmp_path / "gallery", quick=True, runs=tmp_path / "runs",
                                  say=said.append)
    finally:
        numba.set_num_threads(threads)
    assert data["quick"] and data["command"] == "sphvof docs --gallery hydrostatic_tank --quick"
    assert said and "running SPH hydrostatic_tank" in said[0]
    assert gallery.read_numbers(tmp_path / "gallery" / "hydrostatic_tank") == data
    rows = {r[0]: r for r in data["tables"][0]["rows"]}
    bottom = next(r for k, r in rows.items() if k.startswith("bottom probe pressure"))
    assert abs(float(bottom[3].rstrip("%"))) < 2.0
    assert rows["mass final / initial - 1"][1] == "0.0e+00"
    said.clear()
    gallery.regenerate(case, tmp_path / "gallery", quick=True, runs=tmp_path / "runs", say=said.append)
    assert said == []                                        # the run came from the cache


# ----------------------------------------------------------------------------------------------
# the command
# ----------------------------------------------------------------------------------------------
def test_docs_command_refusals(tmp_path, capsys):
    from sphvof.cli import main
    assert main(["docs", "--quick"]) == 2
    assert "allowed: --quick with --gallery" in capsys.readouterr().err
    manual = dataclasses.replace(gallery.BY_NAME["dam_break"], regenerate=None)
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(gallery.BY_NAME, "dam_break", manual)
        mp.setattr(gallery, "CASES", tuple(manual if c.name == "dam_break" else c for c in gallery.CASES))
        assert main(["docs", "--gallery", "dam_break"]) == 2
    assert "not automated yet (run `sphvof compare dam_break`)" in capsys.readouterr().err
    assert main(["docs", "--gallery", "nonsense"]) == 2
    assert "allowed: dam_break, hydrostatic_tank" in capsys.readouterr().err
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("x")
    assert main(["docs", "--out", str(tmp_path / "mine")]) == 2
    assert "sphvof did not write" in capsys.readouterr().err
    assert (tmp_path / "mine" / "notes.txt").is_file()


def test_the_tutorial_scene_is_valid():
    """The scene file shown in the own-scene tutorial loads and validates as it stands."""
    from scenes import scene_from_dict
    text = (DOCS / "tutorials" / "own_scene.md").read_text()
    block = re.search(r"```toml\n(.*?)```", text, re.S).group(1)
    scene = scene_from_dict(tomllib.loads(block))
    assert scene.name == "my_tank" and [s.name for s in scene.outputs.sections] == ["upstream", "downstream"]


# ----------------------------------------------------------------------------------------------
# in a real browser
# ----------------------------------------------------------------------------------------------
CHECK = """<script>
window.addEventListener('load', function () {
  function report() {
    var images = Array.from(document.images).map(function (i) {
      return {src: i.getAttribute('src'), loaded: i.complete && i.naturalWidth > 0}; });
    var maths = Array.from(document.querySelectorAll('div.math, span.math'));
    var out = document.createElement('pre');
    out.id = 'sphvof-check';
    out.textContent = JSON.stringify({
      images: images, math: maths.length,
      typeset: maths.filter(function (m) { return m.querySelector('mjx-container'); }).length,
      errors: document.querySelectorAll('mjx-merror, [data-mjx-error], mtext[mathcolor="red"]').length,
      links: document.querySelectorAll('a[href]').length, title: document.title});
    document.body.appendChild(out);
  }
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) { MathJax.startup.promise.then(report); }
  else { report(); }
});
</script>"""


def _in_chromium(site: Path, docname: str) -> dict:
    """Open a copy of the page (beside it, so its relative links hold) with a script that reports
    each image's state and the typeset equations into the DOM; return that report."""
    page = site / f"{docname}.html"
    probe = page.with_name(f"{page.stem}.browser-check.html")
    probe.write_text(page.read_text().replace("</body>", CHECK + "</body>"))
    with tempfile.TemporaryDirectory() as profile:
        proc = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                               "--disable-background-networking", "--disable-component-update",
                               f"--user-data-dir={profile}", "--virtual-time-budget=10000", "--dump-dom",
                               probe.as_uri()], capture_output=True, text=True, timeout=120)
    m = re.search(r'<pre id="sphvof-check">(.*?)</pre>', proc.stdout, re.S)
    assert m is not None, f"{docname}: no report from chromium (exit {proc.returncode}):\n{proc.stderr[-2000:]}"
    return json.loads(html.unescape(m.group(1)))


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (scripts/install.sh installs it)")
def test_pages_render_in_headless_chromium(site):
    index = _in_chromium(site, "index")
    assert index["title"].startswith("sphvof") and index["links"] > 20
    assert all(i["loaded"] for i in index["images"]), index["images"]

    shown = _in_chromium(site, "gallery/hydrostatic_tank")
    figures = [i for i in shown["images"] if "_images/" in i["src"]]
    assert len(figures) >= 2 and all(i["loaded"] for i in shown["images"]), shown["images"]

    physics = _in_chromium(site, "reference/physics")
    from sph.effects import catalogue
    assert physics["math"] >= len(catalogue())
    assert physics["typeset"] == physics["math"] and physics["errors"] == 0, physics
