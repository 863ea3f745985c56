"""Run specifications, the on-disk run cache and their execution through Dask.

A run is a :class:`RunSpec`: solver, scene (built-in name or TOML path), preset, ``--set``
overrides and resolution (SPH dx or VOF cell size [m]). Its cache key is the SHA-256 of

    (scene hash of the resolved scene, solver, resolution, overrides, source digest)

where the resolved scene is the scene after preset and overrides, with ``numerics.dx`` set to the
resolution (for VOF, ``numerics.dx`` is replaced by the cell size, as compare/runs.py does: VOF
does not read dx), and the source digest is that of the solver's sources and of this package
(:func:`RunSpec.code`: ``sph/`` or ``foam_cases/``, ``scenes/`` and ``sphvof/study/``, by content),
so a commit elsewhere (the docs, compare, the other solver) reuses the runs; each result records
the git version that computed it (:func:`scenes.provenance.code_version`). A run lives in ``ROOT/<key>/`` (``run/`` = the solver's output
folder, ``result.json`` = what the study reads); the folder is written atomically, so it is
complete or absent. Re-running a study computes only the specs whose folder is missing.

Execution: every missing run is one Dask task. By default a ``distributed.LocalCluster`` with
**one worker process of one thread** is started: the machine this was written for has 2 cores,
an SPH run uses both (numba ``prange``, ``NUMBA_NUM_THREADS``), and two runs side by side would
each take about twice as long, which would corrupt the wall times the cost study measures. Runs
therefore go one at a time, each with the whole machine; ``--workers N`` runs N at a time
(throughput over timing fidelity), ``--scheduler ADDRESS`` uses an existing cluster (its workers
must see the same code and the same ``ROOT`` path).

Peak memory: with ``isolate`` (the cost study) the Dask task starts the run in a fresh Python
process (``python -m sphvof.study.worker``) and reads that process's maximum resident set size
from ``os.wait4`` (Linux: the maximum over the process and its waited-for children, so interFoam
is included). Numba's compiled code and arrays are outside tracemalloc's view; the RSS is not.
Without ``isolate`` (the stability suite) runs go in the worker process itself, reusing its
compiled loops, and no memory is recorded.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent.parent


@dataclass(frozen=True)
class RunSpec:
    solver: str                          # "sph" or "foam"
    scene: str                           # a built-in name or a TOML path
    resolution: float                    # SPH dx or VOF cell size [m]
    preset: str | None = None
    overrides: tuple[str, ...] = ()
    label: str = field(default="", compare=False)      # for tables; not part of the key
    isolate: bool = field(default=True, compare=False)  # own process, peak RSS measured

    def resolved(self):
        """The scene this run simulates (SPH: with numerics.dx = resolution)."""
        from scenes import load_scene
        ov = list(self.overrides)
        if self.solver == "sph":
            ov.append(f"numerics.dx={self.resolution!r}")
        # a study runs its cases on purpose, the unstable and the large alike: no refusals
        return load_scene(self.scene, preset=self.preset, overrides=ov, force=True)

    def code(self) -> str:
        """The digest of the sources this run's result depends on: its solver's and the study's."""
        from scenes.provenance import solver_digest, source_digest
        return f"{solver_digest(self.solver)}-study-{source_digest(('sphvof/study',))}"

    def key(self) -> str:
        from scenes import scene_hash
        scene = self.resolved()
        if self.solver == "foam":
            scene = dataclasses.replace(scene, numerics=dataclasses.replace(scene.numerics, dx=self.resolution))
        blob = json.dumps({"scene": scene_hash(scene), "solver": self.solver, "resolution": self.resolution,
                           "options": list(self.overrides), "code": self.code()}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:20]

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @staticmethod
    def from_dict(d: dict) -> "RunSpec":
        d = dict(d)
        d["overrides"] = tuple(d.get("overrides", ()))
        return RunSpec(**d)


def run_folder(root: Path, key: str) -> Path:
    return Path(root) / key


def cached_result(root: Path, key: str) -> dict | None:
    f = run_folder(root, key) / "result.json"
    if f.is_file():
        return json.loads(f.read_text())
    return None


def execute(spec_dict: dict, root: str, version: str) -> dict:
    """One run (a Dask task): compute it unless its folder is complete; return result.json."""
    from scenes.provenance import atomic_folder, write_json
    spec = RunSpec.from_dict(spec_dict)
    key = spec.key()
    hit = cached_result(Path(root), key)
    if hit is not None:
        return hit
    with atomic_folder(run_folder(Path(root), key)) as tmp:
        t0 = time.perf_counter()
        if spec.isolate:
            (tmp / "spec.json").write_text(json.dumps(spec.to_dict()))
            env = dict(os.environ)
            env["PYTHONPATH"] = str(REPO) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
            with open(tmp / "worker.log", "w") as log:
                proc = subprocess.Popen([sys.executable, "-m", "sphvof.study.worker", str(tmp / "spec.json"), str(tmp)],
                                        stdout=log, stderr=subprocess.STDOUT, env=env, cwd=str(REPO))
                if hasattr(os, "wait4"):
                    _, status, usage = os.wait4(proc.pid, 0)
                    proc.returncode = os.waitstatus_to_exitcode(status)
                    peak_kib = usage.ru_maxrss
                else:  # pragma: no cover - not Linux
                    proc.wait()
                    import resource
                    peak_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
            if proc.returncode != 0 or not (tmp / "result.json").is_file():
                raise RuntimeError(f"study run {spec.label or spec} failed (exit {proc.returncode}); "
                                   f"log:\n{(tmp / 'worker.log').read_text()[-3000:]}")
            result = json.loads((tmp / "result.json").read_text())
            result["peak_rss_mb"] = peak_kib / 1024.0
        else:
            from .worker import run_spec
            result = run_spec(spec, tmp)
            result["peak_rss_mb"] = None
        result.update(key=key, process_wall_s=time.perf_counter() - t0, code_version=version,
                      spec=spec.to_dict())
        write_json(tmp / "result.json", result)
    out = cached_result(Path(root), key)
    out["folder"] = str(run_folder(Path(root), key))
    return out


@dataclass
class Outcome:
    results: list[dict]       # in the order of the specs
    computed: int             # how many runs were computed now (the rest came from the cache)


def run_all(specs: list[RunSpec], root: Path, scheduler: str | None = None, workers: int = 1,
            quiet: bool = False, desc: str = "study") -> Outcome:
    """Compute the specs that are not cached (through Dask), return every result."""
    from scenes import code_version
    root = Path(root).resolve()
    root.mkdir(parents=True, exist_ok=True)
    version = code_version()
    keys = [s.key() for s in specs]
    results: dict[str, dict] = {}
    for k in keys:
        hit = cached_result(root, k)
        if hit is not None:
            hit["folder"] = str(run_folder(root, k))
            results[k] = hit
    todo = {}
    for s, k in zip(specs, keys):
        if k not in results and k not in todo:
            todo[k] = s
    if todo:
        results.update(_dask(todo, root, version, scheduler, workers, quiet, desc))
    for r, s in zip((results[k] for k in keys), specs):
        r["label"] = s.label
    return Outcome([results[k] for k in keys], computed=len(todo))


def _dask(todo: dict, root: Path, version: str, scheduler, workers, quiet, desc) -> dict:
    import logging

    from distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm
    if scheduler:
        client, cluster = Client(scheduler), None
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, memory_limit=0,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    try:
        futures = {client.submit(execute, s.to_dict(), str(root), version, pure=False,
                                 key=f"{desc}-{k}"): k for k, s in todo.items()}
        out = {}
        labels = {k: s.label or f"{s.solver} {s.resolution:g}" for k, s in todo.items()}
        tty = sys.stderr.isatty()
        with tqdm(total=len(futures), desc=f"{desc} ({len(futures)} runs to compute)", unit="run",
                  disable=quiet or not tty, dynamic_ncols=True) as bar:
            for i, fut in enumerate(as_completed(futures), 1):
                k = futures[fut]
                out[k] = fut.result()
                bar.set_postfix_str(labels[k])
                bar.update(1)
                if not quiet and not tty:   # a log line per run where no bar can be drawn
                    print(f"[{desc} {i}/{len(futures)}] {labels[k]}: {out[k].get('status')}, "
                          f"{out[k].get('process_wall_s', 0):.1f} s", file=sys.stderr, flush=True)
        return out
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
