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
from scenes.model import Scene

from . import compose as C
from . import guards as G
from .effects import base as P
from .effects import build_effects, common_values
from .kernels import KERNELS
from .neighbours import empty_state, grid_for
from .numerics import derive
from .particles import Particles, make_particles, wall_model
from .state import STATE_FIELDS, State, fields, sensors_for, work_arrays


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


class Simulation:
    """One SPH run of a scene. ``state`` arrays are cell-sorted and change order every step;
    ``pid`` keeps each particle's identity."""

    def __init__(self, scene: Scene, fuse_gather: bool | None = None):
        """``fuse_gather``: whether a step fills the sorted state inside the force pass; None
        (the default) decides by the step's bytes against the largest cache
        (:func:`sph.compose.fuse_gather_for`)."""
        # set-up in one pass: effects -> particles -> derived numerics -> state -> compiled loops
        self.scene = scene
        n = scene.numerics
        self.kernel = KERNELS[n.kernel.value]
        self.effects = build_effects(scene)
        self.shifting = any(e.shift_pair is not None for e in self.effects)
        self.particles: Particles = make_particles(scene, self.effects)
        self.num = derive(scene, self.particles, effects=self.effects)
        self._allocate()
        if fuse_gather is None:
            fuse_gather = C.fuse_gather_for(self.step_bytes())
        # the wall sensors' stage and the fused gather are structure: fixed here, for the run
        self.compiled = C.compose(self.kernel.name, self.effects, integrator=n.integrator.value,
                                  sensors=bool(scene.outputs.sensors), fuse_gather=fuse_gather)
        self.sensors = sensors_for([geo.sensor_face(scene.geometry, s) for s in scene.outputs.sensors],
                                   [s.rate for s in scene.outputs.sensors])
        self._sensor_rows: list[np.ndarray] = []
        self.prm = self.parameters()
        self.t = 0.0
        self.stats = RunStats()
        self.info = np.zeros(10)
        self.res = np.zeros((G.NCHUNK, 6))
        self.dt_floor = 1e-4 * self.num.dt
        self._warm = False
        self.outflow_volume = 0.0   # m^2 (per unit width): fluid removed by outlets, m / rho0
        self.inflow_volume = 0.0    # m^2: fluid added by inflow effects
        # effects acting between steps, each on its own clock: (hook, interval [s])
        self.event_hooks = [(e.on_event, float(e.event_interval(scene, self.num)))
                            for e in self.effects if e.on_event is not None]

    # ------------------------------------------------------------------------------------------
    def parameters(self) -> np.ndarray:
        """The run-time parameter vector: common slots, then each effect's own slots."""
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
        prm[P.GX], prm[P.GY] = s.fluid.g
        prm[P.ETA2] = 0.01 * h * h
        prm[P.NU] = s.fluid.nu
        prm[P.DT_FIXED] = s.numerics.dt if s.numerics.dt_mode.value == "fixed" else 0.0
        prm[P.CFL] = s.numerics.cfl
        prm[P.MAX_DEV] = s.numerics.max_density_deviation
        prm[P.DT_VISC] = num.dt_limits.get("viscous", math.inf)
        prm[P.VERLET_STEPS] = s.numerics.verlet_steps
        for name, value in common_values(s, self.effects).items():
            prm[P.SETTABLE[name]] = value
        for eff in self.effects:
            vals = eff.slot_values(s, num)
            if len(vals) != len(eff.slots):
                raise ValueError(f"effect {eff.name}: {len(vals)} slot values for {len(eff.slots)} slots")
            off = self.compiled.offsets[eff.name]
            prm[off:off + len(vals)] = vals
        return prm

    def _allocate(self):
        pa = self.particles
        n = pa.n
        self.state = State(pa.x.copy(), pa.y.copy(), pa.vx.copy(), pa.vy.copy(), pa.rho.copy(), pa.m.copy(),
                           pa.kind.copy(), pa.pid.copy(), np.zeros(n, np.int32), pa.vx.copy(), pa.vy.copy(),
                           pa.rho.copy())
        self.back = empty_state(n)
        self.next_pid = int(pa.pid.max()) + 1 if n else 0
        self.grid = grid_for(G.wall_box(self.scene), pa.x, pa.y, self.num.support)
        # one cell past the grid: the sink of removed particles (neighbours.compute_cells)
        self.work = work_arrays(n, self.grid.row_len * self.grid.n_rows, shifting=self.shifting,
                                ghost=self._ghost_table())
        self.bounds = G.bounds_for(self.scene, self.num.support)

    def step_bytes(self) -> int:
        """The bytes of the per-particle arrays a step passes over: the state, its spare and the
        evaluation's (not the cell list, the overflow rows, of which a step touches a few rows,
        or the ghost table)."""
        work = [getattr(self.work, name) for name in ("p", "ax", "ay", "drho", "order", "p_rho2", "vol", "shift")]
        return int(sum(a.nbytes for a in (*self.state, *self.back, *work)))

    def _ghost_table(self) -> np.ndarray | None:
        """The wall model's ghost-node vectors by particle id (wall particles keep their ids and
        do not move), or None for a wall model without ghost nodes."""
        model = wall_model(self.effects)
        if model is None or model.ghosts is None:
            return None
        pa = self.particles
        walls = pa.kind == P.WALL
        table = np.zeros((int(pa.pid.max()) + 1, 2))
        table[pa.pid[walls]] = model.ghosts(self.scene, np.column_stack([pa.x[walls], pa.y[walls]]))
        return table

    # the state's and the evaluation's arrays by name (cell-sorted; they change order every step)
    x = property(lambda self: self.state.x)
    y = property(lambda self: self.state.y)
    vx = property(lambda self: self.state.vx)
    vy = property(lambda self: self.state.vy)
    rho = property(lambda self: self.state.rho)
    m = property(lambda self: self.state.m)
    kind = property(lambda self: self.state.kind)
    pid = property(lambda self: self.state.pid)
    cell = property(lambda self: self.state.cell)
    vx0 = property(lambda self: self.state.vx0)
    vy0 = property(lambda self: self.state.vy0)
    rho0 = property(lambda self: self.state.rho0)
    p = property(lambda self: self.work.p)
    ax = property(lambda self: self.work.ax)
    ay = property(lambda self: self.work.ay)
    drho = property(lambda self: self.work.drho)

    # ------------------------------------------------------------------------------------------
    def evaluate(self):
        """The compiled evaluation stage of a step at the current state (no time advance):
        neighbour sort, [summation density], EOS, forces."""
        self.state, self.back = self.compiled.evaluate(self.state, self.back, self.work, self.grid, self.prm)
        fl = self.kind == P.FLUID
        self.info[6] = float(np.max(self.vx[fl] ** 2 + self.vy[fl] ** 2, initial=0.0))
        self.info[7] = float(np.max(self.ax[fl] ** 2 + self.ay[fl] ** 2, initial=0.0))

    def _advance(self, t_stop: float, max_steps: int = 2**62):
        """One call of the compiled ``advance``: at most ``max_steps`` steps towards ``t_stop``.
        Returns (steps taken, guard code); the step count, Verlet phase and the speeds that set
        the next dt are carried in ``info``, so successive calls take the same steps as one."""
        self.state, self.back = self.compiled.advance(
            self.state, self.back, self.work, self.grid, self.prm, self.bounds,
            self.t, t_stop, self.dt_floor, max_steps, self.info, self.res, self.sensors)
        self.t = float(self.info[0])
        if self.sensors.count[0]:
            self._sensor_rows.append(self.sensors.rows[:self.sensors.count[0]].copy())
            self.sensors.count[0] = 0
        return int(self.info[1]), int(self.info[2])

    def sample_sensors(self) -> None:
        """Sample every sensor now (the compiled loop samples them after each step that reaches
        their next sample time): the record's first row, at the start of a run."""
        if self.compiled.sensor_sample is None:
            return
        self.sensors.next_t[:] = self.t
        self.compiled.sensor_sample(self.state, self.work.p, self.work.cell_start, self.grid, self.prm,
                                    self.sensors, self.t)
        self._sensor_rows.append(self.sensors.rows[:1].copy())
        self.sensors.count[0] = 0

    def take_sensor_rows(self) -> np.ndarray:
        """The sensor rows (t, then each sensor's pressure [Pa], NaN where one was not due) taken
        since the last call, in time order."""
        n_cols = self.sensors.interval.size + 1
        rows = np.concatenate(self._sensor_rows) if self._sensor_rows else np.zeros((0, n_cols))
        self._sensor_rows = []
        return rows

    PER_PARTICLE = ("x", "y", "vx", "vy", "rho", "m", "kind", "pid", "cell", "vx0", "vy0", "rho0",
                    "p", "ax", "ay", "drho")

    def _set_arrays(self, arrays: dict) -> None:
        """Replace every per-particle array (``PER_PARTICLE``: a new particle count), with a
        spare state and a sort permutation of the new size."""
        self.state = State(*(np.ascontiguousarray(arrays[name]) for name in STATE_FIELDS))
        n = self.state.x.size
        self.back = empty_state(n)
        self.work = work_arrays(n, self.grid.row_len * self.grid.n_rows, self.work.acc.shape[0],
                                *(arrays[name] for name in ("p", "ax", "ay", "drho")), shifting=self.shifting,
                                ghost=self.work.ghost)

    def _arrays(self) -> dict:
        return {name: getattr(self, name) for name in self.PER_PARTICLE}

    def drop_removed(self) -> float:
        """Drop the particles outlets removed (GONE; the last evaluation sorted them into the sink
        cell at the arrays' end), adding their volume to ``outflow_volume``. Returns it [m^2]."""
        n_keep = int(self.work.cell_start[self.grid.row_len * self.grid.n_rows])
        if n_keep >= self.x.size:
            return 0.0
        gone = self.kind[n_keep:] == P.GONE
        assert gone.all(), "removed particles must be sorted last"
        vol = float(self.m[n_keep:].sum()) / self.scene.fluid.rho0
        self._set_arrays({name: a[:n_keep] for name, a in self._arrays().items()})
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
        self._set_arrays({name: np.concatenate([a, new[name].astype(a.dtype)]) for name, a in self._arrays().items()})
        self.next_pid += k
        if count_inflow:
            self.inflow_volume += k * mass / self.scene.fluid.rho0

    # ------------------------------------------------------------------------------------------
    def save_checkpoint(self, path) -> None:
        """The whole dynamic state as plain arrays in one ``.npz`` (written through a rename), so
        that :meth:`load_checkpoint` continues bit for bit."""
        import os
        from pathlib import Path
        path = Path(path)
        arrays = self._arrays()
        stats = np.array([self.stats.steps, self.stats.wall_seconds, self.stats.compile_seconds,
                          self.stats.t, self.stats.dt_min, self.stats.dt_max,
                          self.stats.max_density_deviation, self.stats.particle_steps])
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, t=np.array(self.t), info=self.info, stats=stats,
                 volumes=np.array([self.outflow_volume, self.inflow_volume, self.next_pid]),
                 sensor_next=self.sensors.next_t, **arrays)
        os.replace(tmp, path)

    CHECKPOINT_ARRAYS = PER_PARTICLE + ("t", "info", "stats", "volumes", "sensor_next")

    def load_checkpoint(self, source) -> None:
        """Restore a state saved by :meth:`save_checkpoint`: ``source`` is the ``.npz`` path or
        the mapping of its arrays (already read and verified by the caller)."""
        if isinstance(source, dict):
            self._load_arrays(source)
        else:
            with np.load(source) as d:
                self._load_arrays(d)

    def _load_arrays(self, d) -> None:
        self._set_arrays({name: np.array(d[name], copy=True) for name in self.PER_PARTICLE})
        self.t = float(d["t"])
        self.info[:] = d["info"]
        st = d["stats"]
        self.outflow_volume, self.inflow_volume = float(d["volumes"][0]), float(d["volumes"][1])
        self.next_pid = int(d["volumes"][2])
        self.sensors.next_t[:] = d["sensor_next"]
        self.stats = RunStats(steps=int(st[0]), wall_seconds=float(st[1]), compile_seconds=float(st[2]),
                              t=float(st[3]), dt_min=float(st[4]), dt_max=float(st[5]),
                              max_density_deviation=float(st[6]), particle_steps=float(st[7]))

    def warm_up(self):
        """Compile everything on a copy-free zero-length advance (excluded from timings)."""
        t0 = time.perf_counter()
        self.evaluate()
        self._advance(self.t)  # t_stop == t: compiles, takes no step
        self.interpolate(np.zeros(1), np.zeros(1))
        self.stats.compile_seconds += time.perf_counter() - t0
        self._warm = True

    # ------------------------------------------------------------------------------------------
    def snapshot(self) -> dict:
        return {k: getattr(self, k).copy() for k in ("x", "y", "vx", "vy", "rho", "p", "m", "kind", "pid")} | {"t": self.t}

    def diagnose(self, code: int) -> dict:
        k = int(self.info[3])
        name = G.GUARD_NAMES.get(code, f"guard {code}")
        if code == G.DT_COLLAPSE:
            msg = (f"{name}: dt = {self.info[4]:.3g} s fell below {self.dt_floor:.3g} s (1e-4 of the "
                   f"initial estimate) at t = {self.t:.6g} s; max |v| = {math.sqrt(self.info[6]):.3g} m/s, "
                   f"max |a| = {math.sqrt(self.info[7]):.3g} m/s^2")
            return {"criterion": name, "t": self.t, "message": msg}
        pos = (float(self.x[k]), float(self.y[k])) if k >= 0 else (math.nan, math.nan)
        detail = ""
        if code == G.DENSITY:
            detail = (f" |rho/rho0 - 1| = {self.info[4]:.3g} > limit "
                      f"{self.scene.numerics.max_density_deviation:g} (numerics.max_density_deviation)")
        elif code == G.LEFT_DOMAIN:
            detail = f" outside the domain {self.scene.geometry.domain.lower}-{self.scene.geometry.domain.upper}"
        elif code == G.NONFINITE:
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
            if code != G.OK or self.t >= t_stop:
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
            self.sample_sensors()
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
            if code != G.OK:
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
        C.interpolator(self.kernel.name)(np.ascontiguousarray(px, float), np.ascontiguousarray(py, float),
                                         fields(self.state, self.work), self.work.cell_start, self.grid,
                                         self.prm, out)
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

