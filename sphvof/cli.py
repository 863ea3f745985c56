"""The ``sphvof`` command line: argument parsing and messages, nothing else.

Exit status: 0 done; 1 ``doctor`` found a failing check; 2 a user mistake (a bad scene or value,
an output folder that is not sphvof's, a run beyond the cost limits without ``--force``, a
corrupt checkpoint): one message naming the key, the value and what is allowed; 3 an unstable
run, with its diagnosis; 4 an OpenFOAM failure; 130 / 143 interrupted by SIGINT / SIGTERM. No
traceback for any of them. Warnings (set-up and run time) go to stderr and into meta.json.
"""
from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

EXIT_USER, EXIT_UNSTABLE, EXIT_FOAM = 2, 3, 4


def _scene_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", metavar="SCENE", help="a built-in scene name (see `sphvof scenes`) or a TOML file")
    p.add_argument("--preset", default=None, help="a preset of the scene (default: its default_preset)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a dotted key of the scene file, e.g. numerics.dx=0.002 "
                        "(effects.NAME=off removes an effect); repeatable")
    p.add_argument("--force", action="store_true",
                   help="run what the checks refuse but a deliberate user may want: a run beyond the "
                        "cost limits, water the walls do not hold, no fluid, or an --out folder of "
                        "files sphvof did not write (replaced)")


def _load(args):
    from scenes import load_scene
    return load_scene(args.scene, preset=args.preset, overrides=args.overrides, force=args.force)


def _warn(lines) -> None:
    for w in lines:
        print(f"sphvof: warning: {w}", file=sys.stderr)


def _out(args, scene, solver: str) -> Path:
    """The output folder: --out or the default, checked before any work and made absolute
    (scenes.provenance.claim_output)."""
    from scenes.provenance import claim_output
    return claim_output(Path(args.out) if args.out else _default_out(scene, solver), args.force)


def _default_out(scene, solver: str) -> Path:
    tag = scene.name + (f"_{scene.preset}" if scene.preset and scene.preset != "modern" else "")
    return Path("runs") / tag / solver


def _say(args, text: str) -> None:
    if not getattr(args, "quiet", False):
        print(text)


# ----------------------------------------------------------------------------------------------
def cmd_check(args) -> int:
    from sph.numerics import LIMITS, derive, estimate
    scene = _load(args)
    num = derive(scene, force=args.force)
    est = estimate(scene)
    print(f"scene {scene.name!r} (preset {scene.preset or '-'}): valid")
    print(f"  effects        : {', '.join(scene.effects.enabled())}")
    print(f"  kernel         : {num.kernel}, dx = {num.dx:g} m, h = {num.h:.4g} m, support = {num.support:.4g} m")
    print(f"  c0             : {num.c0:.4g} m/s (reference speed {num.reference_speed:.4g} m/s), B = {num.B:.4g} Pa")
    print(f"  particle mass  : {num.particle_mass:.4g} kg/m (per unit width)")
    buffer = f" + {num.n_buffer} inflow buffer" if num.n_buffer else ""
    print(f"  particles      : {num.n_fluid} fluid + {num.n_wall} wall{buffer} = "
          f"{num.n_fluid + num.n_wall + num.n_buffer}")
    for name, val in num.dt_limits.items():
        mark = "  <- binds" if name == num.dt_binding else ""
        print(f"  dt limit {name:<9}: {val:.4g} s{mark}")
    if num.dt_binding == "fixed":
        print(f"  dt             : {num.dt:.4g} s (fixed)")
    print(f"  estimated      : {num.estimated_steps} steps to t = {scene.numerics.end_time:g} s "
          f"(dt ~ {num.dt:.3g} s), {num.estimated_memory_mb:.1f} MB")
    print(f"  cost limits    : {est['particles']:.3g} of {LIMITS['particles']:,} particles, "
          f"{est['steps']:.3g} of {LIMITS['steps']:,} steps, {est['memory_mb']:.4g} of "
          f"{LIMITS['memory_mb']:.0f} MB (beyond them: --force)")
    for w in num.warnings:
        print(f"  warning        : {w}")
    return 0


def _post_process(scene, run: Path, solver: str, args) -> None:
    """The post-processing of the scene's kind (``[report] kind``, compare.postprocess) into the
    run folder, or one line saying what the scene lacks for it."""
    try:
        from compare import postprocess
    except ImportError:  # pragma: no cover - an installation without the comparison
        return
    postprocess.after_run(scene, run, solver, say=lambda m: _say(args, m))


def cmd_run(args) -> int:
    scene = _load(args)
    out = _out(args, scene, args.solver)
    if args.solver == "foam":
        import foam_cases
        _say_not_modelled(scene, args)
        with _case_left_on_interrupt(out):
            meta = foam_cases.run_scene(scene, out, cell=args.cell, np=args.np, quiet=args.quiet, force=args.force)
        _say(args, f"interFoam: {meta.get('cells')} cells, {meta.get('steps')} steps, "
                   f"{meta.get('wall_time_s', 0):.1f} s wall -> {out}")
        _post_process(scene, out, "foam", args)
        return 0
    from scenes import SceneError
    from sph.output import resumable, run_sph, work_folder
    if args.resume:
        if scene.numerics.checkpoint_interval <= 0:
            raise SceneError("--resume: numerics.checkpoint_interval is 0 for this scene, so no run of it "
                             "leaves a checkpoint; allowed: --resume with checkpoint_interval > 0 "
                             "(e.g. --set numerics.checkpoint_interval=1.0)")
        if resumable(out, scene):
            _say(args, f"resuming from the checkpoint in {work_folder(out)}")
        else:
            _say(args, f"--resume: no checkpoint of this scene in {work_folder(out)}; starting at t = 0")
    meta = run_sph(scene, out, quiet=args.quiet, resume=args.resume, force=args.force)
    _warn(meta["warnings"])
    _say(args, f"SPH {scene.name} ({scene.preset or '-'}): {meta['particles']['total']} particles, "
               f"{meta['steps']} steps, {meta['solver_seconds']:.1f} s solver + {meta['compile_seconds']:.1f} s "
               f"compile, {meta['particle_steps_per_second'] / 1e6:.2f} M particle-steps/s -> {out}")
    _post_process(scene, out, "sph", args)
    return 0


@contextlib.contextmanager
def _case_left_on_interrupt(case: Path):
    """An interFoam run works in its case folder: an interrupt leaves the case there with the
    time folders written so far, and the message says so (not "no output folder")."""
    try:
        yield
    except KeyboardInterrupt as err:
        if Path(case, "system", "controlDict").is_file():
            err.partial_case = Path(case)
        raise


def _say_not_modelled(scene, args) -> None:
    """The scene's effects the VOF case has no counterpart of (SPH numerics), in one line."""
    from foam_cases.effects import not_modelled_line
    line = not_modelled_line(scene)
    if line:
        _say(args, line)


def cmd_foam_write(args) -> int:
    import foam_cases
    scene = _load(args)
    out = _out(args, scene, "foam")
    case = foam_cases.write_case(scene, out, cell=args.cell, force=args.force)
    _say_not_modelled(scene, args)
    print(f"wrote OpenFOAM case {case}")
    return 0


def cmd_foam_run(args) -> int:
    import foam_cases
    if foam_cases.is_case(args.scene):
        out = Path(args.scene)
        with _case_left_on_interrupt(out):
            meta = foam_cases.run_case(out, np=args.np, quiet=args.quiet, force=args.force)
    else:
        scene = _load(args)
        out = _out(args, scene, "foam")
        _say_not_modelled(scene, args)
        with _case_left_on_interrupt(out):
            meta = foam_cases.run_scene(scene, out, cell=args.cell, np=args.np, quiet=args.quiet, force=args.force)
    _say(args, f"interFoam: {meta.get('cells')} cells, {meta.get('steps')} steps, "
               f"{meta.get('wall_time_s', 0):.1f} s wall -> {out}")
    return 0


def cmd_doctor(args) -> int:
    """One row per external piece (ok or NO, with what was found or what to do); exit status 1
    when any row is NO, so that a script can rely on ``sphvof doctor``."""
    import foam_cases
    rows = foam_cases.doctor()
    width = max(len(r[0]) for r in rows)
    for name, ok, detail in rows:
        print(f"{'ok ' if ok else 'NO '} {name:<{width}}  {detail}")
    failed = [name for name, ok, _ in rows if not ok]
    if failed:
        print(f"sphvof doctor: {len(failed)} check(s) failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def cmd_scenes(args) -> int:
    from scenes import builtin_names, load_scene
    for name in builtin_names():
        print(f"{name:<20} {load_scene(name).description}")
    return 0


def cmd_effects(args) -> int:
    from sph.effects import catalogue
    for e in catalogue():
        role = f" [{e['role'].replace('_', ' ')}]" if e["role"] else ""
        needs = f"; needs {', '.join(e['requires'])}" if e["requires"] else ""
        print(f"{e['name']:<30} {e['summary']}\n{'':<30} {e['reference']}{role}{needs}")
    return 0


# ----------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="sphvof", description="Free-surface flows with SPH and interFoam (VOF), "
                                 "on one scene, compared.")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="run a scene with SPH (default) or interFoam",
                       description="Run a scene and write its output folder (atomically).")
    _scene_args(p)
    p.add_argument("--solver", choices=("sph", "foam"), default="sph")
    p.add_argument("--out", default=None, help="output folder (default runs/SCENE[_PRESET]/SOLVER)")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    p.add_argument("--cell", type=float, default=None, help="VOF cell size [m] (default from the scene's dx)")
    p.add_argument("--np", type=int, default=None,
                   help="VOF MPI processes (default: the cores not busy now, at least 1; 1 runs serial)")
    p.add_argument("--resume", action="store_true",
                   help="SPH: continue a killed run from its last checkpoint (numerics.checkpoint_interval)")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("check", help="validate a scene and print its derived numerics",
                       description="Validate a scene without running it; print h, c0, mass, counts, "
                                   "dt limits, steps and memory.")
    _scene_args(p)
    p.set_defaults(func=cmd_check)

    pf = sub.add_parser("foam", help="write or run the interFoam case of a scene",
                        description="OpenFOAM (interFoam) cases of sphvof scenes.")
    fsub = pf.add_subparsers(dest="foam_command", required=True, metavar="ACTION")
    p = fsub.add_parser("write", help="write the case directory", description="Write a standard OpenFOAM case.")
    _scene_args(p)
    p.add_argument("--cell", type=float, default=None, help="cell size [m]")
    p.add_argument("--out", default=None, help="case folder")
    p.set_defaults(func=cmd_foam_write)
    p = fsub.add_parser("run", help="run a case folder, or write and run a scene",
                        description="Run CASE (an OpenFOAM case folder) or write and run SCENE.")
    _scene_args(p)
    p.add_argument("--cell", type=float, default=None, help="cell size [m] (SCENE only)")
    p.add_argument("--out", default=None, help="case folder (SCENE only)")
    p.add_argument("--np", type=int, default=None,
                   help="MPI processes (default: the cores not busy now, at least 1; 1 runs serial)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_foam_run)

    # `sphvof compare` lives with the comparison (compare/commands.py: add_parser(sub))
    try:
        from compare import commands as compare_commands
    except ImportError:
        compare_commands = None
    if compare_commands is not None:
        compare_commands.add_parser(sub)
    # `sphvof study` lives with the studies (sphvof/study/commands.py: add_parser(sub))
    from sphvof.study import commands as study_commands
    study_commands.add_parser(sub)
    # `sphvof docs` lives with the documentation site (sphvof/docs/commands.py: add_parser(sub))
    from sphvof.docs import commands as docs_commands
    docs_commands.add_parser(sub)

    p = sub.add_parser("doctor", help="state of OpenFOAM, gmsh, MPI and numba",
                       description="Print the state of every external piece.")
    p.set_defaults(func=cmd_doctor)
    p = sub.add_parser("scenes", help="list the built-in scenes", description="List the built-in scenes.")
    p.set_defaults(func=cmd_scenes)
    p = sub.add_parser("effects", help="list the SPH effects with equations and references",
                       description="The physics catalogue.")
    p.set_defaults(func=cmd_effects)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from scenes import SceneError
    from sph.solver import RunInterrupted, SimulationUnstable
    try:
        from foam_cases import FoamError
    except ImportError:  # pragma: no cover
        FoamError = RuntimeError
    import signal
    import threading
    previous = None
    if threading.current_thread() is threading.main_thread():
        # outside the compiled loop (set-up, compilation, writing) SIGTERM unwinds like SIGINT,
        # so the temporary folders are removed; Simulation.run takes both over while it runs
        previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        return args.func(args)
    except SceneError as err:
        print(f"sphvof: error: {err}", file=sys.stderr)
        return EXIT_USER
    except SimulationUnstable as err:
        print(f"sphvof: {err}", file=sys.stderr)
        return EXIT_UNSTABLE
    except FoamError as err:
        print(f"sphvof: OpenFOAM: {err}", file=sys.stderr)
        return EXIT_FOAM
    except RunInterrupted as err:
        kept = (f"the last checkpoint (t = {err.checkpoint_t:.6g} s) is kept in {err.checkpoint_folder}: "
                "rerun with --resume" if err.checkpoint_folder is not None else "no output folder was written")
        print(f"sphvof: interrupted ({err.signal_name}) at t = {err.t:.6g} s; {kept}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt as err:
        name, code = ("SIGTERM", 143) if isinstance(err, Terminated) else ("SIGINT", 130)
        case = getattr(err, "partial_case", None)
        kept = (f"the case {case} holds the run up to here (interFoam's time folders); "
                f"`sphvof foam run {case}` runs it again from t = 0" if case is not None
                else "no output folder was written")
        print(f"sphvof: interrupted ({name}); {kept}", file=sys.stderr)
        return code
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class Terminated(KeyboardInterrupt):
    """SIGTERM outside the compiled loop, raised where Python runs."""


def _raise_terminated(signum, frame):
    raise Terminated()


if __name__ == "__main__":
    sys.exit(main())
