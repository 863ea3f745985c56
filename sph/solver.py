"""The SPH simulation: set-up from a scene, then a plain-Python loop over events (sampling and
output times) that calls the compiled ``advance`` in between. Observers (output writers, samplers,
progress) are plain callables ``f(sim)``.

SIGINT and SIGTERM during :meth:`Simulation.run` are recorded by Python handlers and acted on
between chunks of compiled steps (a signal raised inside a numba call would surface as
``SystemError``): the run stops at the next step boundary with :class:`RunInterrupted`.
"""
from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np

from scenes import geometry as geo
from scenes.model import Scene, Side

from . import compose as C
from .effects import build_effects
from .effects import base as P
from .effects.pressure import eos_function
from .kernels import KERNELS
from .numerics import SphNumerics, derive, grid_for
from .particles import Particles, make_particles
from .sampling import interpolator


def lattice_kernel_sum(kernel, h: float, dx: float) -> float:
    """sum_j W(|x_i - x_j|, h) over a square lattice of spacing dx [1/m^2]."""
    k = int(math.ceil(kernel.support * h / dx)) + 1
    i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1))
    q = np.hypot(i, j).ravel() * dx / h
    return kernel.norm2d / h**2 * sum(kernel.w(float(v)) for v in q)


class SimulationUnstable(RuntimeError):
    """A guard stopped the run; ``diagnosis`` says which criterion, when, where."""

    def __init__(self, diagnosis: dict):
        self.diagnosis = diagnosis
        super().__init__(diagnosis["message"])


class RunInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped :meth:`Simulation.run` at a step boundary (time ``t``).

    A :class:`KeyboardInterrupt`, so that code which cleans up after Ctrl-C does the same here.
    ``checkpoint_t`` and ``checkpoint_folder`` say which checkpoint the run left to resume
    from (``sph.output.run_sph`` fills them in; None when there is none)."""

    def __init__(self, signum: int, t: float):
        self.signum = int(signum)
        self.t = float(t)
        self.checkpoint_t: float | None = None
        self.checkpoint_folder = None
        super().__init__(f"interrupted ({self.signal_name}) at t = {self.t:.6g} s")

    @property
    def signal_name(self) -> str:
        try:
            return signal.Signals(self.signum).name
        except ValueError:
            return f"signal {self.signum}"

    @property
    def exit_code(self) -> int:
        """The shell's code of a process ended by the signal: 128 + its number."""
        return 128 + self.signum


INTERRUPT_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def _recording_signals(received: list):
    """Replace the SIGINT and SIGTERM handlers by ones that only append the signal number to
    ``received``, and restore the previous handlers afterwards. A signal the process ignores
    (a background job's SIGINT) stays ignored. Only the main thread may set handlers; elsewhere
    nothing is replaced (and nothing is recorded)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    try:
        for sig in INTERRUPT_SIGNALS:
            if signal.getsignal(sig) is signal.SIG_IGN:
                continue
            previous[sig] = signal.signal(sig, lambda signum, frame: received.append(signum))
        yield
    finally:
        for sig, handler in previous.items():
            # None: a handler not set from Python, which cannot be put back; the default then
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)


@dataclass
class RunStats:
    steps: int = 0
    wall_seconds: float = 0.0      # time in advance(), compile excluded
    compile_seconds: float = 0.0
    t: float = 0.0
    dt_min: float = math.inf
    dt_max: float = 0.0
    max_density_deviation: float = 0.0
    particle_steps: float = 0.0

    def throughput(self) -> float:
        return self.particle_steps / self.wall_seconds if self.wall_seconds > 0 else 0.0


def solid_raster(scene: Scene, num: SphNumerics) -> tuple[np.ndarray, np.ndarray]:
    """A raster of the walls' solid side, cell dx/4: a fluid particle in a marked cell has crossed
    a wall's surface (by up to 0.4 dx, the raster's resolution). Thin plates of repulsive walls are
    not rastered."""
    dx = num.dx
    cs = dx / 4
    (x0, y0), (x1, y1) = scene.geometry.domain.lower, scene.geometry.domain.upper
    pad = num.support + 8 * dx
    ox, oy = x0 - pad, y0 - pad
    nx = int(math.ceil((x1 - x0 + 2 * pad) / cs))
    ny = int(math.ceil((y1 - y0 + 2 * pad) / cs))
    while nx * ny > 32_000_000:
        cs *= 2
        nx, ny = (nx + 1) // 2, (ny + 1) // 2
    solid = np.zeros((nx, ny), dtype=np.uint8)
    eff = scene.effects
    layers = eff.dynamic_boundary.layers if eff.dynamic_boundary is not None else 0
    # a marked cell reaches up to sqrt(2) cs from its sample point: sampling starts 1.5 cs inside
    # the solid so that no cell reaches across the wall's surface into the fluid
    margin = 1.5 * cs
    from .particles import sph_walls
    for wall in sph_walls(scene):
        if wall.side is Side.both:
            # a thin plate of `layers` layers (centres at (k - (layers-1)/2) dx): its surfaces lie
            # half a spacing outside the outer layers, at +-layers dx / 2
            half = layers * dx / 2 - margin
            if half <= 0:
                continue
            offsets = np.arange(-half, half + 1e-12, cs / 2)
        else:
            depth = max(layers * dx, num.support)
            offsets = np.arange(margin, depth + 1e-12, cs / 2)
            if wall.side is Side.left:
                offsets = -offsets
        for off in offsets:
            pts, _ = geo.sample_path(wall, cs / 2, float(off))
            ix = np.floor((pts[:, 0] - ox) / cs).astype(np.int64)
            iy = np.floor((pts[:, 1] - oy) / cs).astype(np.int64)
            ok = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
            solid[ix[ok], iy[ok]] = 1
    return solid, np.array([ox, oy, 1.0 / cs])


def guard_box(scene: Scene) -> np.ndarray:
    """(x0, y0, x1, y1) a fluid particle must stay in: the domain grown by the wall thickness
    (crossing a wall is the solid raster's test, not this one), and a side holding an atmosphere
    opening moved out by the domain's size (a splash through the open top of a tank falls back;
    it has not left)."""
    from scenes.model import OpeningKind
    (x0, y0), (x1, y1) = scene.geometry.domain.lower, scene.geometry.domain.upper
    n = scene.numerics
    layers = scene.effects.dynamic_boundary.layers if scene.effects.dynamic_boundary else 1
    pad = max(layers * n.dx, 2 * n.h_over_dx * n.dx)
    box = [x0 - pad, y0 - pad, x1 + pad, y1 + pad]
    wx, wy = x1 - x0, y1 - y0
    moved = {"left": (0, x0 - wx), "bottom": (1, y0 - wy), "right": (2, x1 + wx), "top": (3, y1 + wy)}
    for op in scene.geometry.openings:
        if op.kind is OpeningKind.atmosphere:
            k, value = moved[geo.box_side(scene.geometry.domain, op.start, op.end)]   # validated
            box[k] = value
    return np.array(box)


class Simulation:
    """One SPH run of a scene. ``state`` arrays are cell-sorted and change order every step;
    ``pid`` keeps each particle's identity."""

    def __init__(self, scene: Scene):
        self.scene = scene
        n = scene.numerics
        self.kernel = KERNELS[n.kernel.value]
        self.effects = build_effects(scene)
        h = n.h_over_dx * n.dx
        from .numerics import speed_of_sound
        c0, _ = speed_of_sound(scene)
        self.particles: Particles = make_particles(scene, c0, self.kernel.support * h)
        if scene.effects.summation_density is not None:
            # summation on the initial lattice must give rho0 exactly, or the bulk starts with a
            # spurious pressure (0.34 % density = 2 kPa for the paper's dam break)
            # (the inflow buffer's water too: it becomes fluid and enters the fluid's sums)
            water = np.isin(self.particles.kind, P.WATER)
            self.particles.m[water] = scene.fluid.rho0 / lattice_kernel_sum(self.kernel, h, n.dx)
        self.num = derive(scene, self.particles)
        self.compiled = C.compose(self.kernel.name, self.effects, eos_function(scene.effects.tait_eos),
                                  with_summation=scene.effects.summation_density is not None,
                                  integrator=n.integrator.value)
        self.prm = self.parameters()
        self._allocate()
        self.t = 0.0
        self.stats = RunStats()
        self.info = np.zeros(10)
        self.res = np.zeros((C.NCHUNK, 6))
        self.dt_floor = 1e-4 * self.num.dt
        self._warm = False
        self.outflow_volume = 0.0   # m^2 (per unit width): fluid removed by outlets, m / rho0
        self.inflow_volume = 0.0    # m^2: fluid added by inflow effects
        # effects acting between steps, each on its own clock: (hook, interval [s])
        self.event_hooks = [(e.on_event, float(e.event_interval(scene, self.num)))
                            for e in self.effects if e.on_event is not None]

    # ------------------------------------------------------------------------------------------
    def parameters(self) -> np.ndarray:
        """The run-time parameter vector: common slots, then each effect's own."""
        s, num = self.scene, self.num
        h = num.h
        prm = np.zeros(self.compiled.n_params)
        prm[P.H] = h
        prm[P.INV_H] = 1.0 / h
        prm[P.W_NORM] = self.kernel.norm2d / h**2
        prm[P.F_NORM] = self.kernel.norm2d / h**4
        prm[P.SUPPORT2] = num.support**2
        prm[P.C0] = num.c0
        prm[P.RHO0] = s.fluid.rho0
        prm[P.B] = num.B
        prm[P.GAMMA] = s.effects.tait_eos.gamma
        prm[P.GX], prm[P.GY] = s.fluid.g
        prm[P.ETA2] = 0.01 * h * h
        prm[P.NU] = s.fluid.nu
        prm[P.DT_FIXED] = s.numerics.dt if s.numerics.dt_mode.value == "fixed" else 0.0
        prm[P.CFL] = s.numerics.cfl
        prm[P.MAX_DEV] = s.numerics.max_density_deviation
        prm[P.DT_VISC] = num.dt_limits.get("viscous", math.inf)
        prm[P.VERLET_STEPS] = s.numerics.verlet_steps
        prm[P.EXPANSION_GUARD] = 0.0 if s.effects.summation_density is not None else 1.0
        # dynamic boundary particles never go below rho0 (DualSPHysics); others carry no density
        prm[P.WALL_RHO_MIN] = s.fluid.rho0 if s.effects.dynamic_boundary is not None else 0.0
        for eff in self.effects:
            vals = eff.param_values(s, num)
            off = self.compiled.offsets[eff.name]
            prm[off:off + len(vals)] = vals
        return prm

    def _allocate(self):
        pa = self.particles
        n = pa.n
        self.x, self.y, self.vx, self.vy = pa.x.copy(), pa.y.copy(), pa.vx.copy(), pa.vy.copy()
        self.rho, self.m, self.kind, self.pid = pa.rho.copy(), pa.m.copy(), pa.kind.copy(), pa.pid.copy()
        self.p = np.zeros(n)
        self.ax, self.ay, self.drho = np.zeros(n), np.zeros(n), np.zeros(n)
        self.cell = np.zeros(n, np.int64)
        self.vx0, self.vy0, self.rho0 = self.vx.copy(), self.vy.copy(), self.rho.copy()
        self.next_pid = int(self.pid.max()) + 1 if n else 0
        self.buf = [np.empty_like(a) for a in (self.x, self.y, self.vx, self.vy, self.rho, self.m,
                                                self.kind, self.pid, self.cell, self.vx0, self.vy0,
                                                self.rho0)]
        gx0, gy0, cs, ncx, ncy = grid_for(self.scene, pa, self.num.support)
        self.grid_f = np.array([gx0, gy0, 1.0 / cs])
        self.ncx, self.ncy = ncx, ncy
        # one cell past the grid: the sink of removed particles (compose.compute_cells)
        self.cell_start = np.zeros(ncx * ncy + 2, np.int64)
        self.order = np.zeros(n, np.int64)
        self.dom = guard_box(self.scene)
        self.solid, self.solid_f = solid_raster(self.scene, self.num)

    # ------------------------------------------------------------------------------------------
    def _swap_arrays(self, out):
        (self.x, self.y, self.vx, self.vy, self.rho, self.m, self.kind, self.pid, self.cell,
         self.vx0, self.vy0, self.rho0, *self.buf) = out

    def _primary(self):
        return (self.x, self.y, self.vx, self.vy, self.rho, self.m, self.kind, self.pid, self.cell,
                self.vx0, self.vy0, self.rho0)

    def evaluate(self):
        """The compiled evaluation stage of a step at the current state (no time advance):
        neighbour sort, [summation density], EOS, forces."""
        out = self.compiled.evaluate(
            self.x, self.y, self.vx, self.vy, self.rho, self.p, self.m, self.kind, self.pid,
            self.ax, self.ay, self.drho, self.cell, self.vx0, self.vy0, self.rho0, *self.buf,
            self.cell_start, self.order, self.grid_f, self.ncx, self.ncy, self.prm)
        self._swap_arrays(out)
        fl = self.kind == P.FLUID
        self.info[6] = float(np.max(self.vx[fl] ** 2 + self.vy[fl] ** 2, initial=0.0))
        self.info[7] = float(np.max(self.ax[fl] ** 2 + self.ay[fl] ** 2, initial=0.0))

    def _advance(self, t_stop: float, max_steps: int = 2**62):
        """One call of the compiled ``advance``: at most ``max_steps`` steps towards ``t_stop``.
        Returns (steps taken, guard code); the step count, Verlet phase and the speeds that set
        the next dt are carried in ``info``, so successive calls take the same steps as one."""
        b = self.buf
        out = self.compiled.advance(
            self.x, self.y, self.vx, self.vy, self.rho, self.p, self.m, self.kind, self.pid,
            self.ax, self.ay, self.drho, self.cell, self.vx0, self.vy0, self.rho0, *b, self.cell_start, self.order,
            self.grid_f, self.ncx, self.ncy, self.prm, self.dom, self.solid, self.solid_f,
            self.t, t_stop, self.dt_floor, max_steps, self.info, self.res)
        self._swap_arrays(out)
        self.t = float(self.info[0])
        return int(self.info[1]), int(self.info[2])

    PER_PARTICLE = ("x", "y", "vx", "vy", "rho", "m", "kind", "pid", "cell", "vx0", "vy0", "rho0",
                    "p", "ax", "ay", "drho")

    def _resize_scratch(self):
        n = self.x.size
        self.buf = [np.empty(n, a.dtype) for a in self._primary()]
        self.order = np.zeros(n, np.int64)

    def drop_removed(self) -> float:
        """Drop the particles outlets removed (GONE; the last evaluation sorted them into the sink
        cell at the arrays' end), adding their volume to ``outflow_volume``. Returns it [m^2]."""
        n_keep = int(self.cell_start[self.ncx * self.ncy])
        if n_keep >= self.x.size:
            return 0.0
        gone = self.kind[n_keep:] == P.GONE
        assert gone.all(), "removed particles must be sorted last"
        vol = float(self.m[n_keep:].sum()) / self.scene.fluid.rho0
        for name in self.PER_PARTICLE:
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[:n_keep]))
        self._resize_scratch()
        self.outflow_volume += vol
        return vol

    def add_particles(self, xy: np.ndarray, vel: np.ndarray, rho: float | None = None, kind: int = P.FLUID,
                      mass: float | None = None, count_inflow: bool = True) -> None:
        """Append particles (positions, velocities) of ``kind`` (fluid by default) with the fluid's
        particle mass; with ``count_inflow`` their volume is counted in ``inflow_volume``. They
        join the cell order at the next evaluation."""
        k = len(xy)
        if k == 0:
            return
        rho_new = self.scene.fluid.rho0 if rho is None else rho
        if mass is None:
            mass = float(self.m[self.kind == P.FLUID][0]) if (self.kind == P.FLUID).any() else \
                self.scene.fluid.rho0 * self.num.dx**2
        new = {"x": xy[:, 0], "y": xy[:, 1], "vx": vel[:, 0], "vy": vel[:, 1], "rho": np.full(k, rho_new),
               "m": np.full(k, mass), "kind": np.full(k, kind, self.kind.dtype),
               "pid": self.next_pid + np.arange(k, dtype=self.pid.dtype), "cell": np.zeros(k, self.cell.dtype),
               "vx0": vel[:, 0], "vy0": vel[:, 1], "rho0": np.full(k, rho_new), "p": np.zeros(k),
               "ax": np.zeros(k), "ay": np.zeros(k), "drho": np.zeros(k)}
        for name in self.PER_PARTICLE:
            setattr(self, name, np.concatenate([getattr(self, name), new[name].astype(getattr(self, name).dtype)]))
        self.next_pid += k
        self._resize_scratch()
        if count_inflow:
            self.inflow_volume += k * mass / self.scene.fluid.rho0

    # ------------------------------------------------------------------------------------------
    def save_checkpoint(self, path) -> None:
        """The whole dynamic state as plain arrays in one ``.npz`` (written through a rename), so
        that :meth:`load_checkpoint` continues bit for bit."""
        import os
        from pathlib import Path
        path = Path(path)
        arrays = {name: getattr(self, name) for name in self.PER_PARTICLE}
        stats = np.array([self.stats.steps, self.stats.wall_seconds, self.stats.compile_seconds,
                          self.stats.t, self.stats.dt_min, self.stats.dt_max,
                          self.stats.max_density_deviation, self.stats.particle_steps])
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, t=np.array(self.t), info=self.info, stats=stats,
                 volumes=np.array([self.outflow_volume, self.inflow_volume, self.next_pid]), **arrays)
        os.replace(tmp, path)

    CHECKPOINT_ARRAYS = PER_PARTICLE + ("t", "info", "stats", "volumes")

    def load_checkpoint(self, source) -> None:
        """Restore a state saved by :meth:`save_checkpoint`: ``source`` is the ``.npz`` path or
        the mapping of its arrays (already read and verified by the caller)."""
        if isinstance(source, dict):
            self._load_arrays(source)
        else:
            with np.load(source) as d:
                self._load_arrays(d)

    def _load_arrays(self, d) -> None:
        for name in self.PER_PARTICLE:
            setattr(self, name, np.array(d[name], copy=True))
        self.t = float(d["t"])
        self.info[:] = d["info"]
        st = d["stats"]
        self.outflow_volume, self.inflow_volume = float(d["volumes"][0]), float(d["volumes"][1])
        self.next_pid = int(d["volumes"][2])
        self.stats = RunStats(steps=int(st[0]), wall_seconds=float(st[1]), compile_seconds=float(st[2]),
                              t=float(st[3]), dt_min=float(st[4]), dt_max=float(st[5]),
                              max_density_deviation=float(st[6]), particle_steps=float(st[7]))
        self._resize_scratch()

    def warm_up(self):
        """Compile everything on a copy-free zero-length advance (excluded from timings)."""
        t0 = time.perf_counter()
        self.evaluate()
        self._advance(self.t)  # t_stop == t: compiles, takes no step
        interpolator(self.kernel)(np.zeros(1), np.zeros(1), self.x, self.y, self.vx, self.vy, self.rho,
                                  self.p, self.m, self.kind, self.cell_start, self.grid_f, self.ncx,
                                  self.ncy, self.prm, np.zeros((1, 5)))
        self.stats.compile_seconds += time.perf_counter() - t0
        self._warm = True

    # ------------------------------------------------------------------------------------------
    def snapshot(self) -> dict:
        return {k: getattr(self, k).copy() for k in ("x", "y", "vx", "vy", "rho", "p", "m", "kind", "pid")} | {"t": self.t}

    def diagnose(self, code: int) -> dict:
        k = int(self.info[3])
        name = C.GUARD_NAMES.get(code, f"guard {code}")
        if code == C.DT_COLLAPSE:
            msg = (f"{name}: dt = {self.info[4]:.3g} s fell below {self.dt_floor:.3g} s (1e-4 of the "
                   f"initial estimate) at t = {self.t:.6g} s; max |v| = {math.sqrt(self.info[6]):.3g} m/s, "
                   f"max |a| = {math.sqrt(self.info[7]):.3g} m/s^2")
            return {"criterion": name, "t": self.t, "message": msg}
        pos = (float(self.x[k]), float(self.y[k])) if k >= 0 else (math.nan, math.nan)
        detail = ""
        if code == C.DENSITY:
            detail = (f" |rho/rho0 - 1| = {self.info[4]:.3g} > limit "
                      f"{self.scene.numerics.max_density_deviation:g} (numerics.max_density_deviation)")
        elif code == C.LEFT_DOMAIN:
            detail = f" outside the domain {self.scene.geometry.domain.lower}-{self.scene.geometry.domain.upper}"
        elif code == C.NONFINITE:
            detail = f" (v = ({self.vx[k]:.3g}, {self.vy[k]:.3g}) m/s, rho = {self.rho[k]:.4g})"
        msg = (f"unstable: {name} at t = {self.t:.6g} s, fluid particle {int(self.pid[k])} at "
               f"({pos[0]:.5g}, {pos[1]:.5g}) m:{detail}")
        return {"criterion": name, "t": self.t, "particle": int(self.pid[k]), "position": pos,
                "value": float(self.info[4]), "message": msg}

    CHUNK_SECONDS = 0.1     # wall time of one compiled call: the reaction time to a signal
    MAX_CHUNK_STEPS = 100_000
    _chunk = 16             # steps of the first compiled call; then set from the measured step time

    def _advance_to(self, t_stop: float, received: list) -> tuple[int, int]:
        """Advance to ``t_stop`` in chunks of about ``CHUNK_SECONDS`` of compiled steps (the
        chunk length follows the measured cost of a step), checking ``received`` between chunks:
        a recorded signal raises :class:`RunInterrupted` at that step boundary. Returns (steps,
        guard code) of the whole interval; the steps are those of one unbounded call."""
        steps = 0
        while True:
            t0 = time.perf_counter()
            done, code = self._advance(t_stop, self._chunk)
            elapsed = time.perf_counter() - t0
            self.stats.wall_seconds += elapsed
            steps += done
            if done == self._chunk:
                per_step = elapsed / done
                self._chunk = int(min(self.MAX_CHUNK_STEPS,
                                      max(1, self.CHUNK_SECONDS / max(per_step, 1e-9))))
            if code != C.OK or self.t >= t_stop:
                return steps, code
            if received:
                self.stats.steps += steps
                self.stats.particle_steps += steps * self.x.size
                self.stats.t = self.t
                raise RunInterrupted(received[0], self.t)

    def run(self, end_time: float | None = None, events: Iterable[float] = (),
            observers: Iterable[Callable] = (), progress: Callable | None = None) -> RunStats:
        """Advance to ``end_time`` (default: the scene's), stopping at each event time to call the
        observers ``f(sim)``. On a guard failure the last good state (the previous event) is kept
        in ``self.last_good`` and :class:`SimulationUnstable` is raised. SIGINT or SIGTERM after
        the compilation stops the run at the next step boundary (within ``CHUNK_SECONDS``, or
        after the observers running then) with :class:`RunInterrupted`; one that arrives after
        the last step lets the run complete. The previous signal handlers are back when this
        returns or raises."""
        end = self.scene.numerics.end_time if end_time is None else end_time
        if not self._warm:
            self.warm_up()
        stops = self.schedule(events, end)
        observers = list(observers)
        received: list[int] = []
        with _recording_signals(received):
            self._run_events(stops, observers, progress, received)
        return self.stats

    def schedule(self, events: Iterable[float], end: float) -> list[tuple[float, list, bool]]:
        """The stops of a run from now to ``end``: (t, the effects' hooks due then, whether the
        observers run then). The observers' stops are ``events`` and ``end``; each hook's are
        the multiples of its own interval (from t = 0, so a resumed run keeps them), merged into
        an observers' stop less than 1e-9 s away. The hooks therefore act at the same times
        whatever the output and sampling intervals are."""
        eps = 1e-9
        observe = sorted({float(t) for t in events if self.t < t <= end + 1e-12} | {end})
        stops = {t: [[], True] for t in observe}
        keys = np.array(observe)
        for hook, interval in self.event_hooks:
            n = np.arange(math.floor(self.t / interval + eps) + 1, math.floor(end / interval + eps) + 1)
            for t in n * interval:
                k = int(np.searchsorted(keys, t))
                near = [keys[i] for i in (k - 1, k) if 0 <= i < len(keys) and abs(keys[i] - t) < eps]
                stops.setdefault(float(near[0]) if near else float(t), [[], False])[0].append(hook)
        return [(t, hooks, obs) for t, (hooks, obs) in sorted(stops.items())]

    def _run_events(self, stops, observers, progress, received) -> None:
        if self.t == 0.0:
            for ob in observers:
                ob(self)
        self.last_good = self.snapshot()
        for t_stop, hooks, observe in stops:
            if received:
                raise RunInterrupted(received[0], self.t)
            n_now = self.x.size
            steps, code = self._advance_to(t_stop, received)
            self.stats.steps += steps
            self.stats.particle_steps += steps * n_now
            self.stats.t = self.t
            if steps:
                self.stats.dt_min = min(self.stats.dt_min, float(self.info[5]) if code == 0 else self.stats.dt_min)
                self.stats.dt_max = max(self.stats.dt_max, float(self.info[5]))
            self.stats.max_density_deviation = max(self.stats.max_density_deviation, float(self.info[8]))
            if code != C.OK:
                raise SimulationUnstable(self.diagnose(code))
            self.drop_removed()
            for hook in hooks:
                hook(self)
            if not observe:
                continue
            for ob in observers:
                ob(self)
            if progress is not None:
                progress(self)
            self.last_good = self.snapshot()

    # ------------------------------------------------------------------------------------------
    def interpolate(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """(phi, u, v, p, S_f) at points, from the current (cell-sorted) state."""
        out = np.zeros((len(px), 5))
        interpolator(self.kernel)(np.ascontiguousarray(px, float), np.ascontiguousarray(py, float),
                                  self.x, self.y, self.vx, self.vy, self.rho, self.p, self.m, self.kind,
                                  self.cell_start, self.grid_f, self.ncx, self.ncy, self.prm, out)
        return out

    def effect_names(self) -> list[str]:
        return [e.name for e in self.effects]

    def mass(self) -> float:
        """Fluid mass in the domain [kg per metre of width]."""
        return float(self.m[self.kind == P.FLUID].sum())

    def mass_balance(self) -> dict:
        """Volumes [m^2]: in the domain now, removed by outlets, added by inflows; SPH mass is
        exact, so initial + inflow - outflow - now is zero to round-off."""
        now = self.mass() / self.scene.fluid.rho0
        return {"volume": now, "outflow": self.outflow_volume, "inflow": self.inflow_volume}
