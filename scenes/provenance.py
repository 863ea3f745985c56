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
    changes, the gallery's data folders docs/gallery/*/ apart) when run from a checkout."""
    version = _package_version()
    here = Path(__file__).resolve().parent.parent
    try:
        sha = subprocess.run(["git", "-C", str(here), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=5).stdout.strip()
        # the validation gallery's data folders are outputs, which a regeneration rewrites while
        # its later runs go on: they do not make the code dirty
        data = ":(exclude)docs/gallery/*/*"
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no",
                                "--", ".", data], capture_output=True, text=True, timeout=5).stdout.strip()
        if sha:
            version += f"+g{sha}"
            if dirty:
                # a digest of the uncommitted changes, so two different dirty trees never share
                # a cache key (compare/runs.py, the studies' caches)
                diff = subprocess.run(["git", "-C", str(here), "diff", "HEAD", "--binary", "--", ".", data],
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


# Every folder sphvof writes (a run, a case, a report, a study) holds this file: the mark that
# sphvof may replace the folder. A folder without it is the user's, and is never replaced
# unless they say --force.
MARKER = ".sphvof-run"


def owned(folder: Path) -> bool:
    """True for a folder sphvof wrote: it holds MARKER, or it is an output of a version before
    the marker (a run's meta.json or a case's sphvof.json with its code_version, a report's
    summary.json beside report.html)."""
    folder = Path(folder)
    if (folder / MARKER).is_file():
        return True
    for name in ("meta.json", "sphvof.json"):
        try:
            if "code_version" in json.loads((folder / name).read_text()):
                return True
        except (OSError, ValueError, TypeError):
            pass
    return (folder / "summary.json").is_file() and (folder / "report.html").is_file()


def claim_output(final: Path, force: bool = False) -> Path:
    """Check, before any work, that the output folder ``final`` may be written; return it as an
    absolute path (``.`` and relative paths resolved against the working folder).

    Allowed: a path that does not exist yet, an empty folder, or a folder sphvof wrote (it is
    replaced whole when the new output is complete). Refused with a SceneError naming the path:
    a file, a folder of someone else's files (unless ``force``), a place that cannot be written.
    """
    from .loader import SceneError
    final = Path(os.path.abspath(Path(final).expanduser()))
    if final == final.parent:
        raise SceneError(f"--out: {final} is the file system's root; allowed: a folder below it")
    if final.exists() or final.is_symlink():
        if not final.is_dir():
            raise SceneError(f"--out: {final} is a file; allowed: a folder (new, empty, or written "
                             "by sphvof)")
        if not force and not owned(final):
            entries = sorted(p.name for p in final.iterdir())
            if entries:
                shown = ", ".join(repr(e) for e in entries[:3]) + (", ..." if len(entries) > 3 else "")
                raise SceneError(f"--out: {final} holds {len(entries)} {'entry' if len(entries) == 1 else 'entries'} that sphvof did not write "
                                 f"({shown}) and would be replaced; allowed: a new or empty folder, a "
                                 f"folder sphvof wrote (it holds {MARKER}), or --force to replace it")
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(prefix=f".{final.name}.probe-", dir=final.parent)
        os.rmdir(probe)
        if final.is_dir() and not final.is_symlink() and not _holds_cwd(final):
            # it is replaced by renames at the end: try one now (and back) rather than fail
            # then, after the whole run (an immutable folder, a mount point)
            os.rename(final, probe)
            os.rename(probe, final)
    except OSError as err:
        raise SceneError(f"--out: cannot write {final} ({err.strerror}: {err.filename}); allowed: a "
                         "folder in a place you can write") from None
    return final


def mark(folder: Path, kind: str) -> None:
    """Write MARKER into ``folder``: what wrote it, when, with which code."""
    import datetime
    data = {"kind": kind, "code_version": code_version(),
            "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
    (Path(folder) / MARKER).write_text(json.dumps(data, indent=2) + "\n")


@contextlib.contextmanager
def atomic_folder(final: Path, force: bool = False, kind: str = "output"):
    """Yield a temporary folder beside ``final`` (marked as sphvof's); on success it replaces
    ``final`` in one rename, on failure it is removed, so an output folder appears complete or
    not at all. ``final`` is checked first (:func:`claim_output`)."""
    final = claim_output(final, force)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-", dir=final.parent))
    try:
        mark(tmp, kind)
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    replace_folder(tmp, final, force)


def _holds_cwd(folder: Path) -> bool:
    try:
        cwd = Path.cwd().resolve()
    except OSError:
        return False
    folder = folder.resolve()
    return cwd == folder or folder in cwd.parents


def replace_folder(src: Path, final: Path, force: bool = False) -> None:
    """Put the complete folder ``src`` at ``final`` by renames (an existing ``final`` is moved
    aside first and removed after), so ``final`` is never seen half written.

    ``final`` is checked again (:func:`claim_output`: someone may have put files there during
    the run); where it is refused, ``src`` stays where it is and the message names it. A
    ``final`` that holds the working folder (``--out .``) keeps its identity: its old content is
    removed and ``src``'s entries are moved in one by one, so the shell that ran the command
    still sees the folder."""
    from .loader import SceneError
    src, final = Path(src), Path(final)
    if not owned(src):
        mark(src, "output")
    try:
        final = claim_output(final, force)
        _put(src, final)
    except SceneError as err:
        raise SceneError(f"{err}; the complete output is kept in {src}") from None
    except OSError as err:
        raise SceneError(f"--out: cannot replace {final} ({err.strerror}: {err.filename}); the complete "
                         f"output is kept in {src}") from None


def _put(src: Path, final: Path) -> None:
    if final.exists() and _holds_cwd(final):
        for p in final.iterdir():
            if p != src:
                shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
        for p in sorted(src.iterdir(), key=lambda q: q.name == MARKER):   # the marker last
            p.rename(final / p.name)
        src.rmdir()
    elif final.exists():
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
