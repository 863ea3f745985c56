"""Code version and atomic output folders, shared by every writer."""
from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path


def _package_version() -> str:
    try:
        return metadata.version("sphvof")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def code_version() -> str:
    """The package version, plus the git commit (and '.dirty' with a digest of the uncommitted
    changes) when run from a checkout."""
    version = _package_version()
    here = Path(__file__).resolve().parent.parent
    try:
        sha = subprocess.run(["git", "-C", str(here), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5).stdout.strip()
        if sha:
            version += f"+g{sha}"
            if dirty:
                # a digest of the uncommitted changes, so two different dirty trees never share
                # a cache key (compare/runs.py, the studies' caches)
                diff = subprocess.run(["git", "-C", str(here), "diff", "HEAD", "--binary"],
                                      capture_output=True, timeout=10).stdout
                version += ".dirty" + hashlib.sha1(diff).hexdigest()[:8]
    except (OSError, subprocess.SubprocessError):
        pass
    return version


# the packages whose sources decide a solver's results: its own and the scene contract
SOLVER_SOURCES = {"sph": ("sph", "scenes"), "foam": ("foam_cases", "scenes")}


def source_digest(packages: tuple[str, ...], root: Path | None = None) -> str:
    """A digest of the .py and .toml files under the given folders of ``root`` (default: this
    checkout; by relative path and content) and of the package version."""
    here = Path(root) if root is not None else Path(__file__).resolve().parent.parent
    h = hashlib.sha1(_package_version().encode())
    for pkg in packages:
        files = sorted(f for f in (here / pkg).rglob("*") if f.suffix in (".py", ".toml") and f.is_file())
        for f in files:
            h.update(str(f.relative_to(here)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:12]


def solver_digest(solver: str, root: Path | None = None) -> str:
    """``<solver>-<digest>`` of the sources a solver's results depend on (``SOLVER_SOURCES``: its
    package and ``scenes/``). The run caches (compare/runs.py, the studies) key on it, so a commit
    that touches neither (the docs, compare's report, the other solver) reuses the runs on disk,
    and any change that can alter a result reruns them. The git commit stays in every meta.json
    (:func:`code_version`)."""
    return f"{solver}-{source_digest(SOLVER_SOURCES[solver], root)}"


@contextlib.contextmanager
def atomic_folder(final: Path):
    """Yield a temporary folder beside ``final``; on success it replaces ``final`` in one rename,
    on failure it is removed, so an output folder appears complete or not at all."""
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-", dir=final.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    replace_folder(tmp, final)


def replace_folder(src: Path, final: Path) -> None:
    """Put the complete folder ``src`` at ``final`` by renames (an existing ``final`` is moved
    aside first and removed after), so ``final`` is never seen half written."""
    if final.exists():
        old = final.with_name(f".{final.name}.old-{os.getpid()}")
        final.rename(old)
        src.rename(final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        src.rename(final)


def write_csv(path: Path, header: list[str], rows) -> None:
    """Write a CSV table through a temporary file and a rename; floats with 9 significant
    digits. The one writer of both solvers' series (sections.csv, volumes.csv, ...), so SPH and
    VOF files have the same format."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([f"{v:.9g}" if isinstance(v, float) else v for v in r])
    tmp.rename(path)


def write_json(path: Path, data) -> None:
    """Write JSON through a temporary file and a rename."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=False, default=str))
    tmp.rename(path)
