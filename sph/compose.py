"""Compose a scene's effects into compiled particle loops, once per machine.

Structure is fixed here, values travel at run time. From the effects' declarations
(:mod:`sph.effects.base`) the composer writes the source of one Python module for the structure
(kernel, the enabled effects' functions in composition order, integrator) and imports it; numba
compiles its functions with ``cache=True``, so the compiled code is kept beside the module and a
later process with the same structure loads it instead of compiling (PySPH caches its generated
code the same way). The module's name carries a digest of its source and of every source file of
the ``sph`` package, because numba checks only the cached function's own file: a change to an
effect's code makes a new module.

The module holds, for that structure only:

- ``fluid_pair`` / ``wall_pair`` / ``fluid_particle`` / ``sink``: the enabled effects' functions
  called in turn with their slot offsets as literal constants, the contributions summed. The
  effect, kernel and chain functions are ``inline="always"``: numba inlines them at IR level, so
  the loop is one body, as fast as the same terms written out by hand (as plain calls, each with
  its tuple return and error-status check, a force pass costs 25 % more). An effect the scene
  does not name is not in the source, so it is neither compiled nor evaluated;
- ``force_loop``: each pair within the support once (the half of :mod:`sph.neighbours`'s
  stencil after the particle), both particles' terms from the one kernel evaluation, the
  particles split into one chunk per thread that writes the rates of its own slots and keeps
  overflow rows for those past its end (``Work.acc``); ``gather_force_loop``, the same loop
  with the neighbour sort's gather and the equation of state done inside it, each chunk filling
  its slots of the cell order just ahead of its traversal (what a step runs when its arrays
  outgrow the largest cache, :func:`fuse_gather_for`, and nothing comes between the gather and
  the forces: no summation density, no ghost nodes);
  ``summation_loop`` (only with a ``summation`` effect: each particle's full-stencil sum),
  ``eos_loop`` (p, and p / rho^2 and m / rho for the pair terms), ``sink_loop`` (only with a
  sink), ``ghost_loop`` (only with a wall model with ghost nodes: mDBC);
- ``evaluate`` (neighbour sort, [summation density], [ghost nodes], equation of state, forces;
  or the gather, equation of state and forces in one pass) and ``advance``
  (the time loop: between two events no Python runs). One step is the short list of stages in
  ``advance``: time step; update (Verlet; or symplectic predictor, evaluation, corrector);
  [sinks]; evaluation; guards; [the wall sensors due: ``sensor_sample``, only in a scene with
  ``[[outputs.sensors]]``]; [particle shifting: ``shift_loop``, only with a shifting effect].

Parameter values live in the float64 vector ``prm`` (common slots in :mod:`sph.effects.base`,
then each effect's own), so a parameter sweep never recompiles.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numba
from numba import get_num_threads

from .effects.base import N_COMMON, Effect
from .kernels import KERNELS

# no 'nnan'/'ninf': the guards must still see NaN and Inf
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
PAIR_ARGS = "i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm"
PARTICLE_ARGS = "i, s, prm"


def cache_dir() -> Path:
    """Where the generated modules and numba's compiled code live: ``$SPHVOF_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/sphvof`` (``~/.cache/sphvof``); a temporary folder if neither can be written."""
    env = os.environ.get("SPHVOF_CACHE_DIR")
    base = Path(env) if env else Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "sphvof"
    path = base / "loops"
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".write-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
        return path
    except OSError:
        path = Path(tempfile.gettempdir()) / f"sphvof-loops-{os.getuid()}"
        path.mkdir(parents=True, exist_ok=True)
        return path


_SOURCE_DIGEST: str | None = None


def source_digest() -> str:
    """sha256 of every ``.py`` file of the sph package (by content), numba's and Python's versions."""
    global _SOURCE_DIGEST
    if _SOURCE_DIGEST is None:
        h = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
        root = Path(__file__).resolve().parent
        for f in sorted(root.rglob("*.py")):
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
        _SOURCE_DIGEST = h.hexdigest()
    return _SOURCE_DIGEST


UNUSED_DAYS = 14.0
_PRUNED: set[Path] = set()


def prune_cache(folder: Path, unused_days: float = UNUSED_DAYS) -> list[str]:
    """Remove the generated modules of ``folder`` that no process has loaded for ``unused_days``
    (each load touches its module) with numba's cached code of each, once per process and folder.
    Every change to the sph sources makes new modules, so without this the cache only grows (tens
    of MB in a day of development); by last use rather than by source digest, so that two
    checkouts sharing the cache (``bench_sph --against``) do not evict each other."""
    folder = Path(folder)
    if folder in _PRUNED:
        return []
    _PRUNED.add(folder)
    import time
    old = time.time() - unused_days * 86400.0
    removed = []
    for py in folder.glob("sphvof_*.py"):
        try:
            if py.stat().st_mtime >= old:
                continue
            py.unlink()
        except OSError:
            continue        # another process pruned it, or it is in use and being rewritten
        removed.append(py.stem)
        for cached in (folder / "__pycache__").glob(f"{py.stem}.*"):
            try:
                cached.unlink()
            except OSError:
                pass
    return removed


def load_generated(prefix: str, source: str):
    """Write ``source`` as ``<cache>/<prefix>_<digest>.py`` (once: through a rename, so that two
    processes never see half a file) and import it."""
    # a cached function that calls parallel ones links against the threading layer's symbols
    # (allocate_sched, ...), which exist only once the layer is started: start it first
    from numba.np.ufunc.parallel import _launch_threads
    _launch_threads()
    digest = hashlib.sha256((source_digest() + source).encode()).hexdigest()[:20]
    name = f"{prefix}_{digest}"
    if name in sys.modules:
        return sys.modules[name]
    folder = cache_dir()
    prune_cache(folder)
    path = folder / f"{name}.py"
    if not path.exists() or path.read_text() != source:
        tmp = path.with_name(f".{name}.{os.getpid()}.tmp")
        tmp.write_text(source)
        os.replace(tmp, path)
    else:
        os.utime(path)      # in use: the pruning keeps it
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _qualified(fn) -> tuple[str, str]:
    py = getattr(fn, "py_func", fn)
    if "<locals>" in py.__qualname__:
        raise ValueError(f"{py.__qualname__}: an effect's compiled function must be defined at "
                         "module level (the composed module imports it)")
    return py.__module__, py.__qualname__


class _Source:
    """The generated module's text, built up by the composer."""

    def __init__(self):
        self.imports: dict[tuple[str, str], str] = {}
        self.parts: list[str] = []

    def use(self, fn, alias: str) -> str:
        key = _qualified(fn)
        if key not in self.imports:
            self.imports[key] = alias
        return self.imports[key]

    def chain(self, name: str, args: str, calls: list[tuple[str, int]], kind: str = "sum") -> None:
        """``name(args)``: each call ``f(args, off)`` in turn, summed (or or-ed for sinks)."""
        lines = ["@njit(inline=\"always\", fastmath=FASTMATH)", f"def {name}({args}):"]
        if not calls:
            lines.append("    return False" if kind == "or" else "    return 0.0, 0.0, 0.0")
        elif kind == "or":
            lines.append("    return " + " or ".join(f"{f}({args}, {off})" for f, off in calls))
        else:
            for k, (f, off) in enumerate(calls):
                lines.append(f"    ax{k}, ay{k}, dr{k} = {f}({args}, {off})")
            terms = lambda v: " + ".join(f"{v}{k}" for k in range(len(calls)))   # noqa: E731
            lines.append(f"    return {terms('ax')}, {terms('ay')}, {terms('dr')}")
        self.parts.append("\n".join(lines))

    def chain_both(self, name: str, calls: list[tuple[str, str | None, int]]) -> None:
        """``name(PAIR_ARGS)`` for a fluid-fluid pair: i's terms and j's, summed over the effects;
        each effect's shared form where it has one (``calls``: (fluid_pair, fluid_pair_both or
        None, offset)), else its one-sided function from each end."""
        lines = ["@njit(inline=\"always\", fastmath=FASTMATH)", f"def {name}({PAIR_ARGS}):"]
        if not calls:
            lines.append("    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0")
        for k, (one, both, off) in enumerate(calls):
            if both is not None:
                lines.append(f"    ai{k}, bi{k}, di{k}, aj{k}, bj{k}, dj{k} = {both}({PAIR_ARGS}, {off})")
            else:
                lines.append(f"    ai{k}, bi{k}, di{k} = {one}({PAIR_ARGS}, {off})")
                lines.append(f"    aj{k}, bj{k}, dj{k} = {one}(j, i, -x_ij, -y_ij, r2_ij, w_ij, f_ij, s, prm, {off})")
        if calls:
            terms = lambda v: " + ".join(f"{v}{k}" for k in range(len(calls)))   # noqa: E731
            lines.append("    return " + ", ".join(terms(v) for v in ("ai", "bi", "di", "aj", "bj", "dj")))
        self.parts.append("\n".join(lines))

    def text(self, doc: str) -> str:
        imports = "\n".join(f"from {mod} import {qual} as {alias}" for (mod, qual), alias in self.imports.items())
        return "\n\n\n".join([f'"""{doc}"""\n' + _PRELUDE + imports + "\n\nFASTMATH = {" + ", ".join(repr(f) for f in sorted(FASTMATH)) + "}"]
                             + self.parts) + "\n"


_PRELUDE = """import numpy as np
from numba import njit, prange

from sph.effects.base import BUFFER, F_NORM, FLUID, GONE, INV_H, SUPPORT2, VERLET_STEPS, W_NORM, WALL
from sph.guards import DT_COLLAPSE, guard
from sph.integrators import symplectic_correct, symplectic_predict, time_step, verlet_update
from sph.neighbours import R, cell_of, chunk_spans, compute_cells, counting_sort, gather_kind, sort_by_cell, stencil
from sph.state import Fields
"""


def _neighbour_sum(name: str, body: str) -> str:
    """Sum ``body`` over the neighbours j of particle i within the kernel support: the stencil's
    rows, each one contiguous range of the cell-sorted arrays (:func:`sph.neighbours.stencil`)."""
    return f'''@njit(inline="always", fastmath=FASTMATH)
def {name}(i, s, cell, cell_start, grid, prm):
    inv_h = prm[INV_H]
    w_norm = prm[W_NORM]
    f_norm = prm[F_NORM]
    support2 = prm[SUPPORT2]
    x = s.x
    y = s.y
    xi = x[i]
    yi = y[i]
    ci = cell[i]
    cyi = ci // grid.row_len
    cy_lo, cy_hi, cx_lo, cx_hi = stencil(ci - cyi * grid.row_len, cyi, grid)
    sax = 0.0
    say = 0.0
    sdr = 0.0
    for cy in range(cy_lo, cy_hi):
        row = cy * grid.row_len
        for j in range(cell_start[row + cx_lo], cell_start[row + cx_hi + 1]):
            x_ij = xi - x[j]
            y_ij = yi - y[j]
            r2 = x_ij * x_ij + y_ij * y_ij
            if r2 >= support2 or j == i:
                continue
            q = np.sqrt(r2) * inv_h
            a, b, c = {body}(i, j, x_ij, y_ij, r2, w_norm * kernel_w(q), f_norm * kernel_fq(q), s, prm)
            sax += a
            say += b
            sdr += c
    return sax, say, sdr'''


_SENSORS = '''@njit(cache=True, inline="always")
def sensor_due(sn, k, t):
    """Sensor k is due at t: at its sample time to round-off (a step that lands on an event
    lands on it)."""
    return t >= sn.next_t[k] - 1e-9 * sn.interval[k]


@njit(cache=True)
def sensors_due(sn, t):
    for k in range(sn.next_t.size):
        if sensor_due(sn, k, t):
            return True
    return False


@njit(cache=True)
def sensor_sample(s, p, cell_start, grid, prm, sn, t):
    """One row of ``sn.rows`` at t: each due sensor's mean over its face points of the
    Shepard-normalised water pressure sum_j p_j V_j W / sum_j V_j W (fluid and buffer particles
    within the support on the face's water side, which a plate thinner than the support has on
    both; a point with none reads 0, the atmosphere), NaN for a sensor not due;
    each due sensor's next sample time is then the first multiple of its interval after t."""
    row = sn.count[0]
    rows = sn.rows
    n_s = sn.interval.size
    n_pts = sn.px.size // n_s
    inv_h = prm[INV_H]
    w_norm = prm[W_NORM]
    support2 = prm[SUPPORT2]
    x = s.x
    y = s.y
    kind = s.kind
    m = s.m
    rho = s.rho
    rows[row, 0] = t
    for k in range(n_s):
        if not sensor_due(sn, k, t):
            rows[row, 1 + k] = np.nan
            continue
        total = 0.0
        for q in range(k * n_pts, (k + 1) * n_pts):
            pxq = sn.px[q]
            pyq = sn.py[q]
            nxq = sn.nx[q]
            nyq = sn.ny[q]
            cxq, cyq = cell_of(pxq, pyq, grid)
            cy_lo, cy_hi, cx_lo, cx_hi = stencil(cxq, cyq, grid)
            sw = 0.0
            sp = 0.0
            for cy in range(cy_lo, cy_hi):
                start = cy * grid.row_len
                for j in range(cell_start[start + cx_lo], cell_start[start + cx_hi + 1]):
                    kj = kind[j]
                    if kj != FLUID and kj != BUFFER:
                        continue
                    dxq = pxq - x[j]
                    dyq = pyq - y[j]
                    r2 = dxq * dxq + dyq * dyq
                    if r2 >= support2 or dxq * nxq + dyq * nyq > 0.0:
                        continue
                    vw = m[j] / rho[j] * w_norm * kernel_w(np.sqrt(r2) * inv_h)
                    sw += vw
                    sp += vw * p[j]
            if sw > 0.0:
                total += sp / sw
        rows[row, 1 + k] = total / n_pts
        iv = sn.interval[k]
        sn.next_t[k] = (np.floor(t / iv + 1e-9) + 1.0) * iv
    sn.count[0] = row + 1'''


_SHIFT = '''@njit(parallel=True, fastmath=FASTMATH, cache=True)
def shift_loop(s, cell, cell_start, grid, w, prm, dt):
    """Particle shifting: each fluid particle's displacement from its neighbour sums
    (``shift_sum``, the effect's pair function over the full stencil) and the effect's particle
    function into ``w.shift``, then every position moved by it (after the sums: a particle's
    neighbours are read where the step left them)."""
    kind = s.kind
    x = s.x
    y = s.y
    sh = w.shift
    for i in prange(kind.size):
        dx_i = 0.0
        dy_i = 0.0
        if kind[i] == FLUID:
            g1, g2, g3 = shift_sum(i, s, cell, cell_start, grid, prm)
            dx_i, dy_i = shift_particle(i, s, prm, g1, g2, g3, dt)
        sh[i, 0] = dx_i
        sh[i, 1] = dy_i
    for i in prange(kind.size):
        x[i] += sh[i, 0]
        y[i] += sh[i, 1]'''


_GHOST = '''@njit(parallel=True, fastmath=FASTMATH, cache=True)
def ghost_loop(s, ghost, cell_start, grid, prm):
    """The wall model's ghost nodes: for each wall particle b with one (``ghost[pid_b]``, the
    vector to it, fixed at set-up: walls do not move), the water's sums at r_g = r_b + ghost
    (``sph.effects.base.GHOST_SUMS``: fluid and buffer particles within the support), which the
    model's ``ghost_state`` turns into the particle's density and velocity (given its density as
    the step left it)."""
    inv_h = prm[INV_H]
    w_norm = prm[W_NORM]
    f_norm = prm[F_NORM]
    support2 = prm[SUPPORT2]
    x = s.x
    y = s.y
    vx = s.vx
    vy = s.vy
    rho = s.rho
    m = s.m
    kind = s.kind
    pid = s.pid
    for i in prange(kind.size):
        if kind[i] != WALL:
            continue
        gx = ghost[pid[i], 0]
        gy = ghost[pid[i], 1]
        if gx == 0.0 and gy == 0.0:
            continue
        px = x[i] + gx
        py = y[i] + gy
        cx, cy = cell_of(px, py, grid)
        cy_lo, cy_hi, cx_lo, cx_hi = stencil(cx, cy, grid)
        b0 = 0.0
        b1 = 0.0
        b2 = 0.0
        a00 = 0.0
        a01 = 0.0
        a02 = 0.0
        a10 = 0.0
        a11 = 0.0
        a12 = 0.0
        a20 = 0.0
        a21 = 0.0
        a22 = 0.0
        su = 0.0
        sv = 0.0
        for cyy in range(cy_lo, cy_hi):
            row = cyy * grid.row_len
            for j in range(cell_start[row + cx_lo], cell_start[row + cx_hi + 1]):
                kj = kind[j]
                if kj != FLUID and kj != BUFFER:
                    continue
                d_x = x[j] - px
                d_y = y[j] - py
                r2 = d_x * d_x + d_y * d_y
                if r2 >= support2:
                    continue
                q = np.sqrt(r2) * inv_h
                w_gj = w_norm * kernel_w(q)
                f_gj = f_norm * kernel_fq(q)
                # grad_g W(r_g - x_j) = f (r_g - x_j) = -f d_j
                gw_x = -f_gj * d_x
                gw_y = -f_gj * d_y
                m_j = m[j]
                v_j = m_j / rho[j]
                b0 += m_j * w_gj
                b1 += m_j * gw_x
                b2 += m_j * gw_y
                vw = v_j * w_gj
                vgx = v_j * gw_x
                vgy = v_j * gw_y
                a00 += vw
                a01 += d_x * vw
                a02 += d_y * vw
                a10 += vgx
                a11 += d_x * vgx
                a12 += d_y * vgx
                a20 += vgy
                a21 += d_x * vgy
                a22 += d_y * vgy
                su += vw * vx[j]
                sv += vw * vy[j]
        r_b, u_b, v_b = ghost_state((b0, b1, b2, a00, a01, a02, a10, a11, a12, a20, a21, a22, su, sv),
                                    gx, gy, rho[i], prm)
        rho[i] = r_b
        vx[i] = u_b
        vy[i] = v_b'''


_GATHERED = ("x", "y", "vx", "vy", "rho", "m", "pid", "vx0", "vy0", "rho0")


def _gather_slot(indent: str) -> str:
    """Slot g of the cell order filled from particle order[g] of the unsorted state (every array
    but the kind, which ``gather_kind`` moved first, and the cell ids, which the counting sort
    wrote), with its equation of state: p, p / rho^2 and m / rho."""
    lines = ["o = order[g]"] + [f"dst_{f}[g] = src_{f}[o]" for f in _GATHERED] + [
        "rho_g = dst_rho[g]", "p_g = eos(rho_g, prm)", "inv_rho = 1.0 / rho_g", "p[g] = p_g",
        "p_rho2[g] = p_g * inv_rho * inv_rho", "vol[g] = dst_m[g] * inv_rho"]
    return "".join(f"{indent}{line}\n" for line in lines)


_FUSED_DOC = """The neighbour sort's gather and the equation of state, fused into the force pass:
    each chunk fills its own slots of the cell order (from ``order``, the counting sort's
    permutation of the unsorted state ``src`` into ``dst``) just ahead of the traversal, up to the
    end of the R rows above the particle it is at, so that a pair's data are read from the
    caches they were just written to and not, past the L3, from main memory; the slots that an
    earlier chunk's stencils reach past its end are filled first, in a pass of their own. The
    kinds are in cell order already (``gather_kind``: the chunks' split counts fluid slots).

    """

_FUSED_BIND = "".join(f"    {line}\n" for line in (
    ["s = Fields(dst.x, dst.y, dst.vx, dst.vy, dst.rho, w.p, dst.m, dst.kind, w.p_rho2, w.vol)",
     "cell = dst.cell"]
    + [f"src_{f} = src.{f}" for f in _GATHERED] + [f"dst_{f} = dst.{f}" for f in _GATHERED]
    + ["p = w.p", "p_rho2 = w.p_rho2", "vol = w.vol", "n_rows = grid.n_rows"]))


def _force_loop_variants(template: str) -> tuple[str, str]:
    """The force loop's text (with its insertion points) as ``force_loop`` and as
    ``gather_force_loop`` (:data:`_FUSED_DOC`); the pair loop between them is the same text."""
    def fill(text, **parts):
        for key, value in parts.items():
            text = text.replace(f"<{key}>", value)
        return text
    plain = fill(template, signature="force_loop(s, cell, cell_start, grid, w, prm)", doc="", bind="",
                 head="", start="", frontier="", tail="")
    head = ("    # the slots an earlier chunk reaches past its end, before any chunk's traversal\n"
            "    for c in prange(1, n_chunks):\n"
            "        for g in range(spans[c, 0], min(spans[c - 1, 2], spans[c, 1])):\n"
            + _gather_slot(" " * 12))
    start = ("        g = max(lo, min(spans[c - 1, 2], hi)) if c > 0 else lo\n"
             "        row_filled = -1\n")
    frontier = ("            # on entering a row: filled up to the end of the R rows above it (within the chunk)\n"
                "            if cyi != row_filled:\n"
                "                row_filled = cyi\n"
                "                ahead = min(hi, cell_start[min(cyi + R + 1, n_rows) * row_len])\n"
                "                while g < ahead:\n" + _gather_slot(" " * 20) + "                    g += 1\n")
    tail = ("        # the rest of the chunk: removed particles, in the sink cell past the grid\n"
            "        while g < hi:\n" + _gather_slot(" " * 12) + "            g += 1\n")
    fused = fill(template, signature="gather_force_loop(src, dst, cell_start, order, grid, w, prm)",
                 doc=_FUSED_DOC, bind=_FUSED_BIND, head=head, start=start, frontier=frontier, tail=tail)
    return plain, fused


def _loops(with_walls: bool, with_summation: bool, with_sink: bool, symplectic: bool,
           with_sensors: bool = False, with_shift: bool = False, with_ghosts: bool = False,
           fused: bool = False) -> list[str]:
    wall_one = ("                        elif ka == WALL:\n"
                "                            d = wall_pair(a_, b_, sx, sy, r2, w_ij, f_ij, s, prm)[2]\n") if with_walls else ""
    wall_drho = "sd if kind[i] == WALL else 0.0" if with_walls else "0.0"
    out = [f'''@njit(inline="always")
def settle(i, sx, sy, sd, s, prm, ax, ay, drho):
    """Particle i's rates from its pair sums: a fluid particle's plus its particle terms, a wall
    particle's density rate only, nothing for the rest. The rate arrays come as arguments: numba's
    parfors do not store reliably into arrays reached through a tuple inside ``prange``."""
    kind = s.kind
    if kind[i] == FLUID:
        a, b, d = fluid_particle(i, s, prm)
        ax[i] = sx + a
        ay[i] = sy + b
        drho[i] = sd + d
    else:
        ax[i] = 0.0
        ay[i] = 0.0
        drho[i] = {wall_drho}


@njit(inline="always")
def deposit(j, hi, a, b, d, ax, ay, drho, over):
    """j's terms from a pair of a chunk ending at slot hi: into j's rates for one of the chunk's
    own slots, else into the chunk's overflow rows."""
    if j < hi:
        ax[j] += a
        ay[j] += b
        drho[j] += d
    else:
        over[j, 0] += a
        over[j, 1] += b
        over[j, 2] += d


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def <signature>:
    """<doc>Every pair within the kernel support once: j in the half stencil of i (after i in i's
    own row, every slot of the R rows above), so j > i. One distance and kernel evaluation
    gives both particles' terms: for two fluid particles the effects' shared forms
    (``fluid_pair_both``); otherwise the fluid pair terms for a fluid particle, the wall pair
    terms' density rate for a wall particle, each from its own side (f(j, i, -x_ij, ...));
    none for two wall or two buffer particles (the effect contract, sph.effects.base).
    The chunks hold equal numbers of fluid particles (:func:`chunk_spans`), which do most of
    the work, not equal numbers of particles: walls gather in their own rows of the cell order
    (a tall tank's side walls above the water), and an even split left one thread idle for a
    tenth of the pass. Chunk c owns its slots lo_c <= i < hi_c: i's terms add up in registers,
    j's go straight into ax, ay, drho while j < hi_c, and into the chunk's overflow rows
    ``w.acc[c]`` for the R rows past its end (hi_c <= j < reach_c), so no two threads write one
    slot. Since every term i receives comes from a slot before it, i's sums are complete when
    the chunk reaches i, unless an earlier chunk's overflow rows cover i: those slots are
    settled after the loop. The rates are written once per particle, with no pass over
    per-chunk copies of them. Half the candidates and kernel evaluations of summing each
    particle's full stencil; the pair terms are the same functions."""
<bind>    ax = w.ax
    ay = w.ay
    drho = w.drho
    acc = w.acc
    kind = s.kind
    x = s.x
    y = s.y
    n_chunks = acc.shape[0]
    inv_h = prm[INV_H]
    w_norm = prm[W_NORM]
    f_norm = prm[F_NORM]
    support2 = prm[SUPPORT2]
    row_len = grid.row_len
    spans = chunk_spans(kind, cell, cell_start, grid, n_chunks)
<head>    for c in prange(n_chunks):
        lo = spans[c, 0]
        hi = spans[c, 1]
        # the slots an earlier chunk's overflow rows reach are settled after the loop
        settled_from = spans[c - 1, 2] if c > 0 else lo
        over = acc[c]
        over[hi:spans[c, 2]] = 0.0
        ax[lo:hi] = 0.0
        ay[lo:hi] = 0.0
        drho[lo:hi] = 0.0
<start>        for i in range(lo, hi):
            ci = cell[i]
            cyi = ci // row_len
<frontier>            ki = kind[i]
            if ki == GONE:
                continue    # its rates stay zero: the sink cell is in no stencil
            xi = x[i]
            yi = y[i]
            cy_lo, cy_hi, cx_lo, cx_hi = stencil(ci - cyi * row_len, cyi, grid)
            sax = 0.0
            say = 0.0
            sdr = 0.0
            for cy in range(cyi, cy_hi):
                row = cy * row_len
                j0 = i + 1 if cy == cyi else cell_start[row + cx_lo]
                for j in range(j0, cell_start[row + cx_hi + 1]):
                    x_ij = xi - x[j]
                    y_ij = yi - y[j]
                    r2 = x_ij * x_ij + y_ij * y_ij
                    kj = kind[j]
                    # two wall particles (a fifth of the pairs in a tank) or two buffer
                    # particles: no term for either end (effect contract, sph.effects.base)
                    if r2 >= support2 or (kj == ki and ki != FLUID):
                        continue
                    q = np.sqrt(r2) * inv_h
                    w_ij = w_norm * kernel_w(q)
                    f_ij = f_norm * kernel_fq(q)
                    if ki == FLUID and kj == FLUID:
                        a, b, d, aj, bj, dj = fluid_pair_both(i, j, x_ij, y_ij, r2, w_ij, f_ij, s, prm)
                        sax += a
                        say += b
                        sdr += d
                        deposit(j, hi, aj, bj, dj, ax, ay, drho, over)
                        continue
                    # any other pair: each end's one-sided terms, from one call site per
                    # function (each body inlined once, which halves the loop's compile time)
                    for end in range(2):
                        if end == 0:
                            a_ = i
                            b_ = j
                            ka = ki
                            sx = x_ij
                            sy = y_ij
                        else:
                            a_ = j
                            b_ = i
                            ka = kj
                            sx = -x_ij
                            sy = -y_ij
                        a = 0.0
                        b = 0.0
                        d = 0.0
                        if ka == FLUID:
                            a, b, d = fluid_pair(a_, b_, sx, sy, r2, w_ij, f_ij, s, prm)
{wall_one}                        if end == 0:
                            sax += a
                            say += b
                            sdr += d
                        else:
                            deposit(j, hi, a, b, d, ax, ay, drho, over)
            if i >= settled_from:
                settle(i, ax[i] + sax, ay[i] + say, drho[i] + sdr, s, prm, ax, ay, drho)
            else:
                ax[i] += sax
                ay[i] += say
                drho[i] += sdr
<tail>    # the slots that earlier chunks' overflow rows reach: those rows' sums, then settle
    for c in prange(1, n_chunks):
        for i in range(spans[c, 0], min(spans[c - 1, 2], spans[c, 1])):
            if kind[i] == GONE:
                continue
            sx = ax[i]
            sy = ay[i]
            sd = drho[i]
            for e in range(c):
                if spans[e, 1] <= i < spans[e, 2]:
                    sx += acc[e, i, 0]
                    sy += acc[e, i, 1]
                    sd += acc[e, i, 2]
            settle(i, sx, sy, sd, s, prm, ax, ay, drho)''', '''@njit(parallel=True, cache=True)
def eos_loop(rho, m, p, p_rho2, vol, prm):
    """p_i from the equation of state, and the per-particle values of the pair terms."""
    for i in prange(rho.size):
        rho_i = rho[i]
        p_i = eos(rho_i, prm)
        inv_rho = 1.0 / rho_i
        p[i] = p_i
        p_rho2[i] = p_i * inv_rho * inv_rho
        vol[i] = m[i] * inv_rho''']
    # the force loop as itself and, with ``fused``, also with the gather and the equation of
    # state inside it
    marker = '@njit(parallel=True, fastmath=FASTMATH, cache=True)\ndef <signature>'
    pair_helpers, loop = out[0].split(marker)
    plain, gather_force = _force_loop_variants(marker + loop)
    out[0:1] = [pair_helpers.rstrip() + "\n\n\n" + plain] + ([gather_force] if fused else [])
    if with_summation:
        out.append('''@njit(parallel=True, fastmath=FASTMATH, cache=True)
def summation_loop(s, cell, cell_start, grid, prm):
    """rho_i = m_i W(0) + sum_j m_j W_ij for fluid particles."""
    w0 = prm[W_NORM] * kernel_w(0.0)
    rho = s.rho
    kind = s.kind
    m = s.m
    for i in prange(kind.size):
        if kind[i] == FLUID:
            rho[i] = m[i] * w0 + summation_sum(i, s, cell, cell_start, grid, prm)[2]''')
    if with_sink:
        out.append('''@njit(parallel=True, cache=True)
def sink_loop(s, prm):
    """Fluid particles for which a sink holds become GONE, at rest."""
    kind = s.kind
    vx = s.vx
    vy = s.vy
    for i in prange(kind.size):
        if kind[i] == FLUID and sink(i, s, prm):
            kind[i] = GONE
            vx[i] = 0.0
            vy[i] = 0.0''')
    summation = ("    summation_loop(Fields(back.x, back.y, back.vx, back.vy, back.rho, w.p, back.m, back.kind, w.p_rho2, w.vol),\n"
                 "                   back.cell, w.cell_start, grid, prm)\n") if with_summation else ""
    ghosts = "    ghost_loop(back, w.ghost, w.cell_start, grid, prm)\n" if with_ghosts else ""
    if with_ghosts:
        out.append(_GHOST)
    if fused:
        out.append('''@njit(cache=True)
def evaluate(s, back, w, grid, prm):
    """Neighbours (cell ids, counting sort, the kinds in cell order), then the rest of the state
    gathered into ``back`` in cell order with its equation of state inside the force pass
    (``gather_force_loop``): forces and density rates. Returns (sorted, spare)."""
    compute_cells(s, grid)
    counting_sort(s.cell, w.cell_start, w.order, back.cell)
    gather_kind(w.order, s.kind, back.kind)
    gather_force_loop(s, back, w.cell_start, w.order, grid, w, prm)
    return back, s''')
    else:
        out.append(f'''@njit(cache=True)
def evaluate(s, back, w, grid, prm):
    """Neighbours (cell ids, counting sort, the state gathered into ``back`` in cell order),
    [summation density], [the wall particles' state from their ghost nodes], equation of state,
    forces and density rates. Returns (sorted, spare)."""
    sort_by_cell(s, back, w.cell_start, w.order, grid)
{summation}{ghosts}    eos_loop(back.rho, back.m, w.p, w.p_rho2, w.vol, prm)
    force_loop(Fields(back.x, back.y, back.vx, back.vy, back.rho, w.p, back.m, back.kind, w.p_rho2, w.vol),
               back.cell, w.cell_start, grid, w, prm)
    return back, s''')
    if symplectic:
        update = ("        # 2. predictor, forces at the half step, corrector\n"
                  "        symplectic_predict(dt, s, w)\n"
                  "        s, back = evaluate(s, back, w, grid, prm)\n"
                  "        symplectic_correct(dt, s, w, prm)")
    else:
        update = ("        # 2. positions, velocities, densities to the next step (Verlet)\n"
                  "        verlet_update(dt, total % verlet_steps == 0, s, w, prm)")
    sink = ("        # 2b. fluid that crossed a sink leaves every loop from here on\n"
            "        sink_loop(s, prm)\n") if with_sink else ""
    sensor_doc = ", or the sensors' rows are full" if with_sensors else ""
    sensor_room = " and sensors.count[0] < sensors.rows.shape[0]" if with_sensors else ""
    sensor_stage = ("        # 5. the sensors due at the new time: a row of their buffer, which Python drains\n"
                    "        if sensors_due(sensors, t):\n"
                    "            sensor_sample(s, w.p, w.cell_start, grid, prm, sensors, t)\n") if with_sensors else ""
    if with_sensors:
        out.append(_SENSORS)
    shift_stage = ("        # 6. particle shifting: the fluid down its concentration gradient\n"
                   "        shift_loop(Fields(s.x, s.y, s.vx, s.vy, s.rho, w.p, s.m, s.kind, w.p_rho2, w.vol),\n"
                   "                   s.cell, w.cell_start, grid, w, prm, dt)\n") if with_shift else ""
    if with_shift:
        out.append(_SHIFT)
    out.append(f'''@njit(cache=True)
def advance(s, back, w, grid, prm, bounds, t, t_stop, dt_min, max_steps, info, res, sensors):
    """Advance from t to t_stop (or until a guard trips{sensor_doc}). info on return: [t, steps, code,
    particle, value, dt, v2max, a2max, devmax, total steps]; info[6:8] and info[9] are read too.
    Returns (state, spare state): the arrays swap at every evaluation."""
    steps = 0
    code = 0
    who = -1
    val = 0.0
    dt = 0.0
    v2max = info[6]
    a2max = info[7]
    devmax = info[8]
    total = int(info[9])
    verlet_steps = int(prm[VERLET_STEPS])
    while t < t_stop and steps < max_steps{sensor_room}:
        # 1. time step from the state's speeds and accelerations
        dt = time_step(prm, v2max, a2max)
        if dt < dt_min:
            code = DT_COLLAPSE
            val = dt
            break
        # land on t_stop in equal steps no longer than dt: the interval left in whole steps.
        # Cutting only the last step short would give Verlet's v^(n+1) = v^(n-1) + 2 dt a^n
        # a tiny dt, undoing a step's velocity change at every event (so the output and
        # sampling intervals would change the flow); this way dt changes smoothly
        n_left = np.ceil((t_stop - t) / dt - 1e-6)
        last = n_left <= 1.0
        if not last:
            dt = (t_stop - t) / n_left
        else:
            dt = t_stop - t
{update}
{sink}        # 3. neighbours, [summation density], equation of state, forces at the new state
        s, back = evaluate(s, back, w, grid, prm)
        # 4. guards
        guard(s, w, prm, bounds, res)
        t = t_stop if last else t + dt
        steps += 1
        total += 1
        v2max = 0.0
        a2max = 0.0
        devmax = 0.0
        for c in range(res.shape[0]):
            v2max = max(v2max, res[c, 0])
            a2max = max(a2max, res[c, 1])
            devmax = max(devmax, res[c, 2])
            if res[c, 3] > code:
                code = int(res[c, 3])
                who = int(res[c, 4])
                val = res[c, 5]
        if code != 0:
            break
{sensor_stage}{shift_stage}    info[0] = t
    info[1] = steps
    info[2] = code
    info[3] = who
    info[4] = val
    info[5] = dt
    info[6] = v2max
    info[7] = a2max
    info[8] = devmax
    info[9] = total
    return s, back''')
    return out


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Compiled:
    """The loops built for one structure (kernel, effect functions, integrator)."""
    key: tuple
    effects: tuple[Effect, ...]
    offsets: dict
    n_params: int
    module: object          # the generated module (its source: module.__file__)
    force_loop: Callable    # the one a step runs: gather_force_loop where the step fuses the gather into it
    eos_loop: Callable
    evaluate: Callable
    advance: Callable
    summation_loop: Callable | None
    sink_loop: Callable | None
    sensor_sample: Callable | None
    fused_gather: bool = False   # the step fills the sorted state inside the force pass


_CACHE: dict[tuple, Compiled] = {}


def structure_key(kernel_name: str, effects: tuple[Effect, ...], integrator: str, sensors: bool = False,
                  fuse_gather: bool = False) -> tuple:
    """The structure: the functions chosen (module and name), not only the effect names: a
    variant of an effect (Monaghan with or without walls) is another loop."""
    def fns(e):
        return tuple(None if f is None else _qualified(f) for f in
                     (e.fluid_pair, e.fluid_pair_both, e.wall_pair, e.fluid_particle, e.fluid_sink, e.eos,
                      e.summation, e.shift_pair, e.shift_particle, e.ghost_state))
    return (kernel_name, tuple((e.name, fns(e), len(e.slots)) for e in effects), integrator, sensors,
            fuse_gather)


def generate(kernel_name: str, effects: tuple[Effect, ...], integrator: str,
             sensors: bool = False, fuse_gather: bool = False) -> tuple[str, dict, int]:
    """(the module's source, each effect's slot offset, the parameter vector's length)."""
    kern = KERNELS[kernel_name]
    src = _Source()
    src.use(kern.w, "kernel_w")
    src.use(kern.fq, "kernel_fq")
    offsets, off = {}, N_COMMON
    calls: dict[str, list] = {"fluid_pair": [], "wall_pair": [], "fluid_particle": [], "fluid_sink": []}
    both: list[tuple[str, str | None, int]] = []
    eos = summation = shift = ghost = None
    for e in effects:
        offsets[e.name] = off
        for hook, lst in calls.items():
            fn = getattr(e, hook)
            if fn is not None:
                lst.append((src.use(fn, f"{hook}_{len(src.imports)}"), off))
        if e.fluid_pair is not None:
            shared = (src.use(e.fluid_pair_both, f"fluid_pair_both_{len(src.imports)}")
                      if e.fluid_pair_both is not None else None)
            both.append((calls["fluid_pair"][-1][0], shared, off))
        if e.eos is not None:
            eos = src.use(e.eos, "eos")
        if e.summation is not None:
            summation = (src.use(e.summation, "summation_pair"), off)
        if e.shift_pair is not None:
            shift = (src.use(e.shift_pair, "shift_pair"), src.use(e.shift_particle, "shift_law"), off)
        if e.ghost_state is not None:
            ghost = (src.use(e.ghost_state, "ghost_law"), off)
        off += len(e.slots)
    if eos is None:
        raise ValueError("no effect provides the equation of state (role equation_of_state)")
    src.chain("fluid_pair", PAIR_ARGS, calls["fluid_pair"])
    src.chain_both("fluid_pair_both", both)
    src.chain("wall_pair", PAIR_ARGS, calls["wall_pair"])
    src.chain("fluid_particle", PARTICLE_ARGS, calls["fluid_particle"])
    src.chain("sink", PARTICLE_ARGS, calls["fluid_sink"], kind="or")
    if summation:
        src.chain("summation_body", PAIR_ARGS, [summation])
        src.parts.append(_neighbour_sum("summation_sum", "summation_body"))
    if shift:
        src.chain("shift_body", PAIR_ARGS, [shift[::2]])
        src.parts.append(_neighbour_sum("shift_sum", "shift_body"))
        src.parts.append("@njit(inline=\"always\", fastmath=FASTMATH)\n"
                         "def shift_particle(i, s, prm, g1, g2, g3, dt):\n"
                         f"    return {shift[1]}(i, s, prm, {shift[2]}, g1, g2, g3, dt)")
    if ghost:
        src.parts.append("@njit(inline=\"always\", fastmath=FASTMATH)\n"
                         "def ghost_state(g, gx, gy, rho_b, prm):\n"
                         f"    return {ghost[0]}(g, gx, gy, rho_b, prm, {ghost[1]})")
    # the gather goes inside the force pass only where no stage comes between them
    fused = fuse_gather and summation is None and ghost is None
    src.parts += _loops(bool(calls["wall_pair"]), summation is not None, bool(calls["fluid_sink"]),
                        integrator == "symplectic", sensors, shift is not None, ghost is not None,
                        fused)
    doc = ("Composed SPH loops (generated by sph.compose; do not edit).\n\n"
           f"kernel {kernel_name}; integrator {integrator}; {'wall sensors; ' if sensors else ''}"
           f"{'the gather in the force pass; ' if fused else ''}"
           "effects in order, with their slot offsets:\n"
           + "".join(f"  {e.name} @ prm[{offsets[e.name]}:{offsets[e.name] + len(e.slots)}]\n" for e in effects)
           + "\nnumba caches the compiled code beside this file (cache=True).\n")
    return src.text(doc), offsets, off


def compose(kernel_name: str, effects: tuple[Effect, ...], integrator: str = "verlet",
            sensors: bool = False, fuse_gather: bool = False) -> Compiled:
    """Build (or fetch: from this process's memo, else from the disk cache) the loops for this
    kernel, set of effects and integrator, with the wall sensors' stage when ``sensors``, and
    the gather inside the force pass when ``fuse_gather`` (:func:`fuse_gather_for`) and the
    effects allow it."""
    key = structure_key(kernel_name, effects, integrator, sensors, fuse_gather)
    if key in _CACHE:
        return _CACHE[key]
    source, offsets, n_params = generate(kernel_name, effects, integrator, sensors, fuse_gather)
    mod = load_generated("sphvof_loops", source)
    comp = Compiled(key=key, effects=effects, offsets=offsets, n_params=n_params, module=mod,
                    force_loop=getattr(mod, "gather_force_loop", mod.force_loop), eos_loop=mod.eos_loop,
                    evaluate=mod.evaluate,
                    advance=mod.advance, summation_loop=getattr(mod, "summation_loop", None),
                    sink_loop=getattr(mod, "sink_loop", None),
                    sensor_sample=getattr(mod, "sensor_sample", None),
                    fused_gather=hasattr(mod, "gather_force_loop"))
    _CACHE[key] = comp
    return comp


_INTERPOLATOR_SOURCE = '''"""Kernel interpolation at points for the kernel {kernel} (generated by sph.compose; do not edit)."""
import numpy as np
from numba import njit, prange

from sph.effects.base import BUFFER, FLUID, INV_H, SUPPORT2, W_NORM
from sph.neighbours import cell_of, stencil
from {module} import {w} as kernel_w


@njit(parallel=True, cache=True)
def interpolate(px, py, s, cell_start, grid, prm, out):
    """out[k] = (phi, u, v, p, S_f) at point k (sph.sampling)."""
    inv_h = prm[INV_H]
    w_norm = prm[W_NORM]
    support2 = prm[SUPPORT2]
    x = s.x
    y = s.y
    for k in prange(px.size):
        cxi, cyi = cell_of(px[k], py[k], grid)
        cy_lo, cy_hi, cx_lo, cx_hi = stencil(cxi, cyi, grid)
        sf = 0.0
        sw = 0.0
        su = 0.0
        sv = 0.0
        sp = 0.0
        for cy in range(cy_lo, cy_hi):
            row = cy * grid.row_len
            for j in range(cell_start[row + cx_lo], cell_start[row + cx_hi + 1]):
                dxk = px[k] - x[j]
                dyk = py[k] - y[j]
                r2 = dxk * dxk + dyk * dyk
                if r2 >= support2 or s.m[j] == 0.0:
                    continue
                vw = s.m[j] / s.rho[j] * w_norm * kernel_w(np.sqrt(r2) * inv_h)
                if s.kind[j] == FLUID or s.kind[j] == BUFFER:
                    sf += vw
                    su += vw * s.vx[j]
                    sv += vw * s.vy[j]
                    sp += vw * s.p[j]
                else:
                    sw += vw
        phi = 0.0
        if sw < 0.9:
            phi = min(max(sf / (1.0 - sw), 0.0), 1.0)
        out[k, 0] = phi
        if sf > 1e-9:
            out[k, 1] = su / sf
            out[k, 2] = sv / sf
            out[k, 3] = sp / sf
        else:
            out[k, 1] = np.nan
            out[k, 2] = np.nan
            out[k, 3] = np.nan
        out[k, 4] = sf
'''


def interpolator(kernel_name: str) -> Callable:
    """The compiled point interpolator for a kernel (:mod:`sph.sampling`), disk-cached as the loops."""
    kern = KERNELS[kernel_name]
    mod, w = _qualified(kern.w)
    return load_generated("sphvof_interp", _INTERPOLATOR_SOURCE.format(kernel=kernel_name, module=mod, w=w)).interpolate


DEFAULT_CACHE_BYTES = 32 << 20


def last_level_cache_bytes() -> int:
    """The size of the CPU's largest cache (Linux's /sys/devices/system/cpu/cpu0/cache), 32 MB
    where it cannot be read."""
    sizes = []
    for entry in Path("/sys/devices/system/cpu/cpu0/cache").glob("index*/size"):
        try:
            text = entry.read_text().strip()
        except OSError:
            continue
        scale = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30}.get(text[-1:].upper(), 1)
        digits = text.rstrip("KkMmGg")
        if digits.isdigit():
            sizes.append(int(digits) * scale)
    return max(sizes) if sizes else DEFAULT_CACHE_BYTES


def fuse_gather_for(step_bytes: int, cache_bytes: int | None = None) -> bool:
    """Whether a step should fill the sorted state inside the force pass (``gather_force_loop``):
    when its arrays (``step_bytes``: the two states and the evaluation's per-particle arrays)
    outgrow the largest cache. Past it, separate gather and EOS passes leave the force pass to
    read the sorted state back from main memory, and the fused pass is faster (whole steps of the
    weak flume at 320 k particles, 73 MB of such arrays: 1.02-1.10 in six runs); within it, the
    separate passes are (0.93 at 5.5 k particles, 0.96 at 21 k; at 80 k, 18 MB against 32 MB of
    L3, 0.94-1.02).
    docs/sph.md, Throughput."""
    return step_bytes > (last_level_cache_bytes() if cache_bytes is None else cache_bytes)


def threads() -> int:
    return get_num_threads()
