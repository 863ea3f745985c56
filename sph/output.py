"""Run a scene with SPH and write its outputs, atomically.

The output folder holds, when complete:

- ``particles.pvd`` and ``particles/particles_NNNN.vtu`` (meshio): position, velocity, gauge
  pressure (Tait p, 0 at rho0, as the paper's), density, mass [kg per metre of width], kind
  (0 fluid, 1 wall, 3 inflow buffer), id;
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
import hashlib
import io
import json
import math
import platform
import shutil
import sys
import time
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from scenes import SceneError, code_version, scene_hash, scene_to_dict
from scenes.model import Scene
from scenes.provenance import atomic_folder, claim_output, replace_folder, write_csv, write_json
from scenes.quantities import front_points, front_x

from .compose import threads
from .numerics import check_budget
from .sampling import front_position, make_solid_mask, section_quantities
from .solver import RunInterrupted, Simulation, SimulationUnstable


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
                                   "mass": state["m"], "kind": state["kind"].astype(np.int32),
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
        self.sections, self.probes, self.fronts, self.volumes, self.sensors = [], [], [], [], []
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
        names = [s.name for s in self.scene.outputs.sensors]
        for row in sim.take_sensor_rows():
            for name, p in zip(names, row[1:]):
                if np.isfinite(p):
                    self.sensors.append((float(row[0]), name, float(p)))

    def write(self, folder: Path) -> None:
        write_csv(folder / "sections.csv", ["t", "section", "x", "depth", "mean_u", "max_u", "q"], self.sections)
        write_csv(folder / "probes.csv", ["t", "probe", "x", "y", "phi", "u", "v", "p"], self.probes)
        # x: the largest x with phi >= 1/2 (compare's definition); x_leading: the leading particle
        write_csv(folder / "fronts.csv", ["t", "front", "x", "x_leading"], self.fronts)
        # water volume per unit width [m^2]: in the domain, removed by outlets, added by inflows
        write_csv(folder / "volumes.csv", ["t", "volume", "outflow", "inflow"], self.volumes)
        if self.scene.outputs.sensors:
            # each sensor's mean pressure over its face [Pa] at its own rate (compare.sensors)
            write_csv(folder / "sensors.csv", ["t", "sensor", "p"], self.sensors)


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


class Extremes:
    """The largest fluid speed and density deviation at the events (an observer), for the
    run-time warnings of :func:`run_warnings`. Kept in the run's ``extra`` record, so a
    checkpoint carries them over a resume."""

    def __init__(self, extra: dict):
        self.extra = extra
        extra.setdefault("extremes", {"speed": 0.0, "speed_t": 0.0, "deviation": 0.0, "deviation_t": 0.0})

    @property
    def record(self) -> dict:
        return self.extra["extremes"]

    def __call__(self, sim: Simulation) -> None:
        from .effects.base import FLUID
        fluid = sim.kind == FLUID
        if not fluid.any():
            return
        rec = self.record
        speed = float(np.sqrt(np.max(sim.vx[fluid] ** 2 + sim.vy[fluid] ** 2)))
        deviation = float(np.max(np.abs(sim.rho[fluid] / sim.scene.fluid.rho0 - 1.0)))
        if speed > rec["speed"]:
            rec["speed"], rec["speed_t"] = speed, sim.t
        if deviation > rec["deviation"]:
            rec["deviation"], rec["deviation_t"] = deviation, sim.t


# a weakly compressible model holds while the density stays within a few per cent of rho0 and
# the flow speed below a tenth of c0 (Monaghan 1994: density error ~ (v/c0)^2)
WARN_DENSITY_DEVIATION = 0.05
WARN_MACH = 0.1


def run_warnings(sim: Simulation, extremes: Extremes) -> list[str]:
    """What a finished run should tell its user: the set-up warnings of derive() and what the
    run measured beyond the weakly compressible model's assumptions."""
    out = list(sim.num.warnings)
    rec = extremes.record
    dev = max(rec["deviation"], sim.stats.max_density_deviation)
    if dev > WARN_DENSITY_DEVIATION:
        out.append(f"the density deviated by up to {dev:.1%} from rho0 (t = {rec['deviation_t']:.4g} s at "
                   f"the events), beyond the {WARN_DENSITY_DEVIATION:.0%} a weakly compressible model "
                   "assumes: pressures are unreliable there; a larger c0 (numerics.c0_factor) or a "
                   "finer dx reduces it")
    mach = rec["speed"] / sim.num.c0
    if mach > WARN_MACH:
        out.append(f"the fluid reached {rec['speed']:.3g} m/s (t = {rec['speed_t']:.4g} s), "
                   f"{mach:.0%} of c0 = {sim.num.c0:.3g} m/s (above {WARN_MACH:.0%}: density error "
                   f"~ (v/c0)^2 = {mach ** 2:.1%}); raise numerics.c0_factor or numerics.reference_speed")
    return out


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


CHECKPOINT_MANIFEST = "checkpoint.json"
CHECKPOINT_FORMAT = 1


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _manifest_digest(body: dict) -> str:
    """The manifest's own checksum: sha256 of its other entries as canonical JSON."""
    return _sha256(json.dumps({k: v for k, v in body.items() if k != "sha256"}, sort_keys=True).encode())


def _json_bytes(data) -> bytes:
    """Plain JSON, floats written exactly (repr), no conversion of unknown types: a value JSON
    cannot hold is an error here, not a silently different record after a resume."""
    return json.dumps(data, allow_nan=True).encode()


def _write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


class Checkpointer:
    """At each checkpoint time, in the run's work folder: the solver state
    (``checkpoint-NNNN.npz``, arrays), the observers' records (``resume-NNNN.json``: output
    entries, sampled rows, mass and resume times) and last ``checkpoint.json``, the manifest:
    scene hash, t, the two file names with their sha256, and its own checksum. Each file is
    written through a rename and the manifest names files of its own checkpoint only, so a run
    killed at any moment leaves the previous complete checkpoint or the new one, never a mix;
    files no manifest names are removed after the manifest is written."""

    def __init__(self, folder: Path, times: list[float], fields: "FieldWriter", sampler: "Sampler",
                 extra: dict, scene: Scene):
        self.folder, self.times, self.fields, self.sampler, self.extra = folder, times, fields, sampler, extra
        self.scene_hash = scene_hash(scene)
        self.t: float | None = None     # the time of the last checkpoint written or restored

    def __call__(self, sim: Simulation) -> None:
        k = next((i for i, t in enumerate(self.times) if abs(sim.t - t) < 1e-9), None)
        if k is None:
            return
        npz, rec_name = f"checkpoint-{k + 1:04d}.npz", f"resume-{k + 1:04d}.json"
        sim.save_checkpoint(self.folder / npz)
        rec = {"t": sim.t, "entries": [list(e) for e in self.fields.entries], "extra": self.extra,
               "sampler": {k: [list(r) for r in getattr(self.sampler, k)] for k in SAMPLER_RECORDS}}
        rec_bytes = _json_bytes(rec)
        _write_bytes(self.folder / rec_name, rec_bytes)
        body = {"format": CHECKPOINT_FORMAT, "scene_hash": self.scene_hash, "t": sim.t,
                "files": {npz: _sha256((self.folder / npz).read_bytes()), rec_name: _sha256(rec_bytes)}}
        body["sha256"] = _manifest_digest(body)
        write_json(self.folder / CHECKPOINT_MANIFEST, body)
        self.t = sim.t
        remove_checkpoint_files(self.folder, keep=set(body["files"]))

    def restore(self, sim: Simulation, state: dict) -> None:
        """Continue from ``state`` (:func:`read_checkpoint`'s verified content)."""
        sim.load_checkpoint(state["arrays"])
        rec = state["record"]
        self.fields.entries = [(float(t), str(name)) for t, name in rec["entries"]]
        for k in SAMPLER_RECORDS:
            setattr(self.sampler, k, [tuple(r) for r in rec["sampler"][k]])
        self.extra.update(rec["extra"])
        self.t = sim.t


SAMPLER_RECORDS = ("sections", "probes", "fronts", "volumes", "sensors")


def remove_checkpoint_files(folder: Path, keep: set[str] = frozenset()) -> None:
    """Remove the checkpoint files in ``folder`` (all, or all but ``keep`` and the manifest)."""
    for path in list(folder.glob("checkpoint-*.npz")) + list(folder.glob("resume-*.json")):
        if path.name not in keep:
            path.unlink(missing_ok=True)
    if not keep:
        (folder / CHECKPOINT_MANIFEST).unlink(missing_ok=True)


def work_folder(out: Path) -> Path:
    """Where a checkpointed run writes until it completes (then renamed to ``out``)."""
    return out.with_name(f".{out.name}.partial")


def _corrupt(path: Path, why: str) -> SceneError:
    return SceneError(f"--resume: the checkpoint {path} {why}; it cannot be resumed from: rerun "
                      "without --resume to start again at t = 0 (the work folder is replaced)")


def read_checkpoint(out: Path, scene: Scene) -> dict | None:
    """The checkpoint a killed run of this very scene left beside ``out``, read and verified:
    {'t', 'arrays' (the solver state), 'record' (the observers'), 'folder'}. None when there is
    none (no work folder, no manifest, or the manifest of another scene: a fresh start).

    Raises :class:`scenes.SceneError`, naming the file, when the checkpoint is damaged: a
    manifest that is not the one written (unreadable, or its own checksum differs), a file it
    names missing or with another sha256, arrays or records that do not read back or disagree
    on t. All of it is checked before anything is compiled."""
    work = work_folder(Path(out))
    mpath = work / CHECKPOINT_MANIFEST
    try:
        raw = mpath.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as err:
        raise _corrupt(mpath, f"cannot be read ({err.strerror})") from None
    try:
        man = json.loads(raw)
        ok = isinstance(man, dict) and man.get("sha256") == _manifest_digest(man)
    except (ValueError, UnicodeDecodeError):
        ok = False
    if not ok:
        raise _corrupt(mpath, "is not a manifest sphvof wrote (unreadable, or edited: its "
                              "checksum differs)")
    if man.get("format") != CHECKPOINT_FORMAT:
        raise _corrupt(mpath, f"has format {man.get('format')!r}; this sphvof reads format "
                              f"{CHECKPOINT_FORMAT}")
    if man.get("scene_hash") != scene_hash(scene):
        return None
    files = man.get("files") or {}
    data = {}
    for name, digest in files.items():
        path = work / name
        try:
            data[name] = path.read_bytes()
        except OSError:
            raise _corrupt(path, f"named by {CHECKPOINT_MANIFEST} is missing") from None
        if _sha256(data[name]) != digest:
            raise _corrupt(path, f"is damaged (its sha256 differs from the one in {CHECKPOINT_MANIFEST}: "
                                 "truncated or overwritten)")
    npz = next((n for n in files if n.endswith(".npz")), None)
    rec = next((n for n in files if n.endswith(".json")), None)
    if npz is None or rec is None:
        raise _corrupt(mpath, "names no state (.npz) or no records (.json)")
    try:
        with np.load(io.BytesIO(data[npz]), allow_pickle=False) as d:
            arrays = {k: d[k] for k in Simulation.CHECKPOINT_ARRAYS}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
        raise _corrupt(work / npz, f"does not read back ({type(err).__name__}: {err})") from None
    try:
        record = json.loads(data[rec])
        t_rec = float(record["t"])
        _ = [record["entries"], record["extra"]] + [record["sampler"][k] for k in SAMPLER_RECORDS]
    except (ValueError, UnicodeDecodeError, KeyError, TypeError) as err:
        raise _corrupt(work / rec, f"does not read back ({type(err).__name__}: {err})") from None
    t = float(arrays["t"])
    if not (t == t_rec == float(man.get("t", math.nan))):
        raise _corrupt(mpath, f"disagrees with its files on t ({man.get('t')!r}, {t!r}, {t_rec!r})")
    return {"t": t, "arrays": arrays, "record": record, "folder": work}


def resumable(out: Path, scene: Scene) -> bool:
    """A killed run of this very scene left a checkpoint to continue from; a damaged one raises
    :class:`scenes.SceneError` (see :func:`read_checkpoint`)."""
    return read_checkpoint(out, scene) is not None


def run_sph(scene: Scene, out: Path, quiet: bool = False, sim: Simulation | None = None,
            resume: bool = False, force: bool = False) -> dict:
    """Run the scene and write the output folder; return meta.json's content.

    Without checkpoints (``numerics.checkpoint_interval = 0``) the run writes into a temporary
    folder that replaces ``out`` when complete. With checkpoints it writes into ``.OUT.partial``
    beside ``out``, saves a restart state every interval (:class:`Checkpointer`), and renames the
    folder to ``out`` when complete; ``resume = True`` continues a killed run from its last
    checkpoint (the scene must be the same: its hash is checked) and ends with the same result as
    an uninterrupted run, bit for bit (the same events, the same deterministic loops). The
    checkpoint is verified (:func:`read_checkpoint`) before the solver is built and compiled.

    SIGINT or SIGTERM stop the run with :class:`sph.solver.RunInterrupted` (its
    ``checkpoint_t`` and ``checkpoint_folder`` name the checkpoint kept for ``--resume``, None
    when there is none); no ``out`` is written."""
    t_start = time.perf_counter()
    # before anything is built: the output folder may be written, the run fits the limits
    out = claim_output(out, force)
    if sim is None and not force:
        check_budget(scene)
    checkpoints = checkpoint_times(scene)
    state = read_checkpoint(out, scene) if resume and checkpoints else None
    sim = sim or Simulation(scene)
    if sim.num.n_fluid + sim.num.n_buffer == 0 and not force:
        raise SceneError(f"numerics.dx: {scene.numerics.dx:g} m places no fluid particle in geometry.water; "
                         "allowed: a finer dx (or --force to run the walls alone)")
    times = output_times(scene)
    samples = sample_times(scene)
    status, diagnosis = "ok", None
    if checkpoints:
        folder_cm = _work_folder(out, keep=state is not None, force=force)
    else:
        folder_cm = atomic_folder(out, force, kind="sph run")
    with folder_cm as tmp:
        fields = FieldWriter(tmp, times)
        sampler = Sampler(scene, ds=scene.numerics.dx / 2, support=sim.num.support)
        sim.warm_up()  # compile before the bar starts: its ETA is the solver's
        extra = {"mass_initial": sim.mass(), "resumed_at": []}
        extremes = Extremes(extra)
        observers = [fields, sampler, extremes]
        ckpt = None
        if checkpoints:
            ckpt = Checkpointer(tmp, checkpoints, fields, sampler, extra, scene)
            if state is not None:
                ckpt.restore(sim, state)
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
        except RunInterrupted as err:
            if ckpt is not None and ckpt.t is not None:
                err.checkpoint_t, err.checkpoint_folder = ckpt.t, tmp
            raise
        finally:
            progress.close()
        write_pvd(tmp / "particles.pvd", fields.entries)
        sampler.write(tmp)
        remove_checkpoint_files(tmp)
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
            "warnings": run_warnings(sim, extremes),
            "effects": effects_record(sim),
            "code_version": code_version(),
            "python": platform.python_version(),
            "threads": threads(),
            "gather_in_force_pass": sim.compiled.fused_gather,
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
                        "series": ["sections.csv", "probes.csv", "fronts.csv", "volumes.csv"]
                        + (["sensors.csv"] if scene.outputs.sensors else [])},
        }
        write_json(tmp / "meta.json", meta)
    if status != "ok":
        raise SimulationUnstable(diagnosis)
    return meta


@contextlib.contextmanager
def _work_folder(out: Path, keep: bool, force: bool = False):
    """The persistent work folder of a checkpointed run, renamed to ``out`` when the run
    completes. An existing one is replaced unless ``keep`` (a verified checkpoint to resume).
    A run that stops on an exception or an interrupt keeps it when it holds a checkpoint (to
    resume) and removes it otherwise (nothing in it could be used)."""
    work = work_folder(out)
    if work.exists() and not keep:
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    try:
        yield work
    except BaseException:
        if not (work / CHECKPOINT_MANIFEST).exists():
            shutil.rmtree(work, ignore_errors=True)
        raise
    replace_folder(work, out, force)
