"""Run a scene with SPH and write its outputs, atomically.

The output folder holds, when complete:

- ``particles.pvd`` and ``particles/particles_NNNN.vtu`` (meshio): position, velocity, gauge
  pressure (Tait p, 0 at rho0, as the paper's), density, kind (0 fluid, 1 wall, 3 inflow buffer), id;
- ``sections.csv`` (t, section, x, depth, mean_u, max_u, q), ``probes.csv`` (t, probe, x, y, phi,
  u, v, p), ``fronts.csv`` (t, front, x), sampled every ``outputs.sample_interval``;
- ``meta.json``: status, resolved scene, derived numerics, the effects that ran (with equation and
  reference), code version, steps, wall and compile time, throughput, mass balance.

It is written to a temporary folder and renamed when done, so it appears complete or not at all.
A run stopped by a guard still completes its folder, with ``status = "unstable"``, the diagnosis
and ``last_good.vtu``; then :class:`sph.solver.SimulationUnstable` is raised to the caller.
"""
from __future__ import annotations

import contextlib
import json
import math
import pickle
import platform
import shutil
import sys
import time
from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from scenes import code_version, scene_hash, scene_to_dict
from scenes.model import Scene
from scenes.provenance import atomic_folder, replace_folder, write_csv, write_json
from scenes.quantities import front_points, front_x

from .compose import threads
from .sampling import front_position, make_solid_mask, section_quantities
from .solver import Simulation, SimulationUnstable


def output_times(scene: Scene) -> list[float]:
    o, end = scene.outputs, scene.numerics.end_time
    if o.times:
        return sorted({t for t in o.times if t <= end + 1e-12} | {0.0, end})
    if o.interval > 0:
        n = int(math.floor(end / o.interval + 1e-9))
        return [round(k * o.interval, 12) for k in range(n + 1)] + ([end] if n * o.interval < end - 1e-9 else [])
    return [0.0, end]


def sample_times(scene: Scene) -> list[float]:
    dt, end = scene.outputs.sample_interval, scene.numerics.end_time
    n = int(math.floor(end / dt + 1e-9))
    return [round(k * dt, 12) for k in range(1, n + 1)]


def write_vtu(path: Path, state: dict) -> None:
    n = len(state["x"])
    pts = np.column_stack([state["x"], state["y"], np.zeros(n)])
    vel = np.column_stack([state["vx"], state["vy"], np.zeros(n)])
    mesh = meshio.Mesh(pts, [("vertex", np.arange(n).reshape(-1, 1))],
                       point_data={"velocity": vel, "pressure": state["p"], "density": state["rho"],
                                   "kind": state["kind"].astype(np.int32),
                                   "id": state["pid"].astype(np.int64)})
    meshio.write(path, mesh, file_format="vtu")


def write_pvd(path: Path, entries: list[tuple[float, str]]) -> None:
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
    lines += [f'    <DataSet timestep="{t:.10g}" group="" part="0" file={quoteattr(f)}/>' for t, f in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    path.write_text("\n".join(lines))


class FieldWriter:
    """Writes a VTU at each output time (an observer)."""

    def __init__(self, folder: Path, times: list[float]):
        self.folder = folder
        self.times = times
        self.entries: list[tuple[float, str]] = []
        (folder / "particles").mkdir(parents=True, exist_ok=True)

    def __call__(self, sim: Simulation) -> None:
        if not any(abs(sim.t - t) < 1e-9 for t in self.times):
            return
        name = f"particles/particles_{len(self.entries):04d}.vtu"
        write_vtu(self.folder / name, sim.snapshot())
        self.entries.append((sim.t, name))


class Sampler:
    """Sections, probes and fronts at every sampling time (an observer)."""

    def __init__(self, scene: Scene, ds: float, support: float):
        self.scene = scene
        self.ds = ds
        self.sections, self.probes, self.fronts, self.volumes = [], [], [], []
        (_, y0), (_, y1) = scene.geometry.domain.lower, scene.geometry.domain.upper
        self.lines = []
        solid_mask = make_solid_mask(scene, support)
        for s in scene.outputs.sections:
            lo = y0 if s.y_min is None else s.y_min
            hi = y1 if s.y_max is None else s.y_max
            n = max(1, int(math.ceil((hi - lo) / ds)))
            ys = lo + (np.arange(n) + 0.5) * (hi - lo) / n
            self.lines.append((s, ys, (hi - lo) / n, solid_mask(np.full(n, s.x), ys)))
        # the surge front as scenes.quantities defines it for both solvers, over the domain's width
        (x0, _), (x1, _) = scene.geometry.domain.lower, scene.geometry.domain.upper
        self.front_grids = []
        for f in scene.outputs.fronts:
            X, Y = front_points(f.y_min, f.y_max, x0, x1, ds)
            self.front_grids.append((f, X, Y, solid_mask(X, Y)))

    def __call__(self, sim: Simulation) -> None:
        t = sim.t
        for s, ys, dy, solid in self.lines:
            out = sim.interpolate(np.full(len(ys), s.x), ys)
            out[solid, :2] = 0.0        # no water inside a wall (make_solid_mask)
            q = section_quantities(out[:, 0], out[:, 1], dy)
            self.sections.append((t, s.name, s.x, q["depth"], q["mean_u"], q["max_u"], q["q"]))
        if self.scene.outputs.probes:
            pts = np.array([p.point for p in self.scene.outputs.probes])
            out = sim.interpolate(pts[:, 0], pts[:, 1])
            for p, row in zip(self.scene.outputs.probes, out):
                self.probes.append((t, p.name, p.point[0], p.point[1], row[0], row[1], row[2], row[3]))
        for f, X, Y, solid in self.front_grids:
            self.fronts.append((t, f.name, front_x(X, np.where(solid, 0.0, sim.interpolate(X, Y)[:, 0])),
                                front_position(sim.x, sim.y, sim.kind, f.y_min, f.y_max)))
        bal = sim.mass_balance()
        self.volumes.append((t, bal["volume"], bal["outflow"], bal["inflow"]))

    def write(self, folder: Path) -> None:
        write_csv(folder / "sections.csv", ["t", "section", "x", "depth", "mean_u", "max_u", "q"], self.sections)
        write_csv(folder / "probes.csv", ["t", "probe", "x", "y", "phi", "u", "v", "p"], self.probes)
        # x: the largest x with phi >= 1/2 (compare's definition); x_leading: the leading particle
        write_csv(folder / "fronts.csv", ["t", "front", "x", "x_leading"], self.fronts)
        # water volume per unit width [m^2]: in the domain, removed by outlets, added by inflows
        write_csv(folder / "volumes.csv", ["t", "volume", "outflow", "inflow"], self.volumes)


class Progress:
    """A tqdm bar over simulated time (t, dt, ETA); nothing when quiet or not on a terminal."""

    def __init__(self, end: float, quiet: bool):
        self.bar = None
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=end, unit="s", unit_scale=False, desc="SPH", dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| t={n:.3f}/{total:.3f} s [{elapsed}<{remaining}]{postfix}")

    def __call__(self, sim: Simulation) -> None:
        if self.bar is not None:
            self.bar.update(sim.t - self.bar.n)
            self.bar.set_postfix_str(f"dt={sim.info[5]:.2e} s, {sim.stats.throughput() / 1e6:.2f} M particle-steps/s")

    def close(self):
        if self.bar is not None:
            self.bar.close()


def effects_record(sim: Simulation) -> list[dict]:
    out = []
    for e in sim.effects:
        params = getattr(sim.scene.effects, e.name)
        out.append({"name": e.name, "equation": e.summary, "reference": e.reference,
                    "params": scene_to_dict(params),
                    "compiled": [f.__name__ for f in e.compiled_functions()]})
    return out


def checkpoint_times(scene: Scene) -> list[float]:
    dt, end = scene.numerics.checkpoint_interval, scene.numerics.end_time
    if dt <= 0:
        return []
    n = int(math.floor(end / dt + 1e-9))
    return [round(k * dt, 12) for k in range(1, n + 1) if k * dt < end - 1e-9]


class Checkpointer:
    """At each checkpoint time, the solver state (``checkpoint.npz``) and the observers' records
    (``resume.pkl``) in the run's work folder, both written through a rename."""

    def __init__(self, folder: Path, times: list[float], fields: "FieldWriter", sampler: "Sampler",
                 extra: dict):
        self.folder, self.times, self.fields, self.sampler, self.extra = folder, times, fields, sampler, extra

    def __call__(self, sim: Simulation) -> None:
        if not any(abs(sim.t - t) < 1e-9 for t in self.times):
            return
        sim.save_checkpoint(self.folder / "checkpoint.npz")
        rec = {"t": sim.t, "entries": self.fields.entries, "extra": self.extra,
               "sampler": {k: getattr(self.sampler, k) for k in ("sections", "probes", "fronts", "volumes")}}
        tmp = self.folder / ".resume.pkl.tmp"
        tmp.write_bytes(pickle.dumps(rec))
        tmp.replace(self.folder / "resume.pkl")

    def restore(self, sim: Simulation) -> None:
        rec = pickle.loads((self.folder / "resume.pkl").read_bytes())
        sim.load_checkpoint(self.folder / "checkpoint.npz")
        if abs(sim.t - rec["t"]) > 1e-12:
            raise RuntimeError(f"checkpoint.npz (t = {sim.t}) and resume.pkl (t = {rec['t']}) disagree")
        self.fields.entries = list(rec["entries"])
        for k, v in rec["sampler"].items():
            setattr(self.sampler, k, list(v))
        self.extra.update(rec["extra"])


def work_folder(out: Path) -> Path:
    """Where a checkpointed run writes until it completes (then renamed to ``out``)."""
    return out.with_name(f".{out.name}.partial")


def resumable(out: Path, scene: Scene) -> bool:
    """A killed run of this very scene left a checkpoint to continue from."""
    work = work_folder(Path(out))
    try:
        stamp = json.loads((work / "scene_hash.json").read_text())
    except (OSError, ValueError):
        return False
    return stamp.get("scene_hash") == scene_hash(scene) and (work / "resume.pkl").exists()


def run_sph(scene: Scene, out: Path, quiet: bool = False, sim: Simulation | None = None,
            resume: bool = False) -> dict:
    """Run the scene and write the output folder; return meta.json's content.

    Without checkpoints (``numerics.checkpoint_interval = 0``) the run writes into a temporary
    folder that replaces ``out`` when complete. With checkpoints it writes into ``.OUT.partial``
    beside ``out``, saves a restart state every interval, and renames the folder to ``out`` when
    complete; ``resume = True`` continues a killed run from its last checkpoint (the scene must
    be the same: its hash is checked) and ends with the same result as an uninterrupted run,
    bit for bit (the same events, the same deterministic loops)."""
    out = Path(out)
    t_start = time.perf_counter()
    sim = sim or Simulation(scene)
    times = output_times(scene)
    samples = sample_times(scene)
    checkpoints = checkpoint_times(scene)
    status, diagnosis = "ok", None
    if checkpoints:
        folder_cm = _work_folder(out, scene, resume)
    else:
        folder_cm = atomic_folder(out)
    with folder_cm as tmp:
        fields = FieldWriter(tmp, times)
        sampler = Sampler(scene, ds=scene.numerics.dx / 2, support=sim.num.support)
        sim.warm_up()  # compile before the bar starts: its ETA is the solver's
        extra = {"mass_initial": sim.mass(), "resumed_at": []}
        observers = [fields, sampler]
        if checkpoints:
            ckpt = Checkpointer(tmp, checkpoints, fields, sampler, extra)
            if resume and (tmp / "resume.pkl").exists():
                ckpt.restore(sim)
                extra["resumed_at"] = list(extra["resumed_at"]) + [sim.t]
            observers.append(ckpt)
        progress = Progress(scene.numerics.end_time, quiet)
        try:
            sim.run(events=sorted(set(times) | set(samples) | set(checkpoints)), observers=observers,
                    progress=progress)
        except SimulationUnstable as err:
            status, diagnosis = "unstable", err.diagnosis
            write_vtu(tmp / "last_good.vtu", sim.last_good)
            diagnosis["last_good"] = {"t": sim.last_good["t"], "file": "last_good.vtu"}
        finally:
            progress.close()
        write_pvd(tmp / "particles.pvd", fields.entries)
        sampler.write(tmp)
        for name in ("checkpoint.npz", "resume.pkl", "scene_hash.json"):
            (tmp / name).unlink(missing_ok=True)
        st = sim.stats
        bal = sim.mass_balance()
        meta = {
            "solver": "sph",
            "status": status,
            "diagnosis": diagnosis,
            "scene": scene_to_dict(scene),
            "scene_hash": scene_hash(scene),
            "preset": scene.preset,
            "numerics": sim.num.as_dict(),
            "effects": effects_record(sim),
            "code_version": code_version(),
            "python": platform.python_version(),
            "threads": threads(),
            "particles": {"fluid": sim.num.n_fluid, "wall": sim.num.n_wall, "inflow_buffer": sim.num.n_buffer,
                          "total": sim.x.size},
            "steps": st.steps,
            "t_end": st.t,
            "dt_min": st.dt_min if st.steps else None,
            "dt_max": st.dt_max,
            "max_density_deviation": st.max_density_deviation,
            "mass_initial": extra["mass_initial"],
            "mass_final": sim.mass(),
            "volume_balance": {"outflow": bal["outflow"], "inflow": bal["inflow"],
                               "in_domain": bal["volume"]},
            "resumed_at": extra["resumed_at"],
            "compile_seconds": st.compile_seconds,
            "solver_seconds": st.wall_seconds,
            "wall_seconds": time.perf_counter() - t_start,
            "particle_steps_per_second": st.throughput(),
            "outputs": {"fields": [f for _, f in fields.entries], "times": [t for t, _ in fields.entries],
                        "series": ["sections.csv", "probes.csv", "fronts.csv", "volumes.csv"]},
        }
        write_json(tmp / "meta.json", meta)
    if status != "ok":
        raise SimulationUnstable(diagnosis)
    return meta


@contextlib.contextmanager
def _work_folder(out: Path, scene: Scene, resume: bool):
    """The persistent work folder of a checkpointed run: kept when the run is killed or fails
    (to resume), renamed to ``out`` when it completes."""
    work = work_folder(out)
    if work.exists() and not (resume and resumable(out, scene)):
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    write_json(work / "scene_hash.json", {"scene_hash": scene_hash(scene)})
    yield work
    replace_folder(work, out)
