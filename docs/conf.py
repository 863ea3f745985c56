"""Sphinx configuration of the sphvof documentation site (built by `sphvof docs`)."""
import sys
from importlib.metadata import PackageNotFoundError, version as _version
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if (ROOT / "sphvof").is_dir():          # a build of the repository's docs/ (a copy imports the installed package)
    sys.path.insert(0, str(ROOT))

project = "sphvof"
author = "the sphvof authors"
copyright = "the sphvof authors, MIT licence"
try:
    release = _version("sphvof")
except PackageNotFoundError:
    release = "unknown"
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",    # MathJax 3 served from _static/mathjax: nothing is fetched
    "sphvof.docs",               # the generated pages: scene and physics references, the gallery
]
mathjax_path = "mathjax/tex-chtml.js"

source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "examples", "**/.*"]
myst_enable_extensions = ["colon_fence"]
myst_heading_anchors = 3
nitpicky = True
smartquotes = False          # text quotes as written: keys and values read as in a scene file

html_theme = "furo"
html_title = "sphvof"
html_static_path = []
html_last_updated_fmt = None
html_copy_source = False
html_show_sourcelink = False
