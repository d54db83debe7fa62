"""The `macob` command: explore, render, and the study commands evaluate, sweep, report."""

from __future__ import annotations

import argparse
import functools
import os
import sys
from pathlib import Path

import numpy as np

from macob import version
from macob.dmp import DEFAULT_VARIANT
from macob.envs import BACKENDS, make_env
from macob.envs.render import write_png, write_video
from macob.evaluate.competence import evaluate_trial
from macob.evaluate.exploration import TABLE_SPACES, exploration_cells
from macob.exploration.architectures import ARCHITECTURES, REGRESSIONS
from macob.exploration.relink import relink_scene
from macob.exploration.store import TrialStore
from macob.exploration.trial import DEFAULT_CHECKPOINT_EVERY, TrialInterrupted, explore
from macob.extras import MissingExtra
from macob.limits import MAX_FPS, MAX_RENDER_SIZE, check_int
from macob.report import main_summary, write_committed_statistics, write_report
from macob.report.key import with_key
from macob.slurm import emit_slurm, run_indexed_trial
from macob.sweep import SweepInterrupted, sweep


class CommandError(Exception):
    """A user error the CLI reports in one line."""


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends in "(default: ...)", except required ones, flags and options
    whose default is None (their help says what happens without them)."""

    def _get_help_string(self, action):
        if action.required or action.default is None or action.default is False:
            return action.help
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (exit code 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _path(text: str) -> str:
    """A path argument: an empty one would silently mean the current directory."""
    if not text:
        raise argparse.ArgumentTypeError("must name a file or directory, got ''")
    return text


def _add_env_options(parser: argparse.ArgumentParser):
    parser.add_argument("--env", default="reference",
                        help=f"environment: {', '.join(BACKENDS)}")
    parser.add_argument("--noise", type=float, default=0.0,
                        help="stick-angle noise std in units of pi; the paper's noisy "
                             "condition is 0.1")
    parser.add_argument("--dmp", default=DEFAULT_VARIANT, help="DMP basis variant: A, B or G")
    parser.add_argument("--scene", metavar="PATH",
                        help="an MJCF scene file (docs/scenes.md) or a shipped scene name; "
                             "default: the environment's own scene")


def _env(args, **options):
    """The environment of --env, --noise, --dmp and --scene."""
    scene = {} if args.scene is None else {"scene": args.scene}
    return make_env(args.env, noise=args.noise, dmp=args.dmp, **scene, **options)


def cmd_explore(args) -> int:
    before = TrialStore(args.out).committed()
    trial = explore(arch=args.arch, env=_env(args), iterations=args.iterations, seed=args.seed,
                    out=args.out, checkpoint_every=args.checkpoint_every,
                    interest_form=args.interest_form, regression=args.regression,
                    progress=not args.quiet, wait=args.wait)
    cells = {name: exploration_cells(trial.layout.project(trial.sensory, name))
             for name in TABLE_SPACES}
    counts = np.bincount(trial.module_index, minlength=len(trial.module_names))
    top = np.argsort(-counts)[:5]
    if before >= args.iterations:
        print(f"{trial.path} holds a finished trial: left alone")
    elif before:
        print(f"resumed from iteration {before}")
    print(f"{trial.config['arch']} on {trial.config['env']['env']}: {trial.iterations} "
          f"iterations in {trial.path}")
    print("cells reached: " + ", ".join(f"{k} {v}" for k, v in cells.items()))
    print("most chosen modules: " + ", ".join(
        f"{trial.module_names[i]} {counts[i] / trial.iterations:.0%}" for i in top))
    return 0


def parse_motor(args, motor_dim: int) -> np.ndarray:
    """A motor command (motor_dim,) in [-1, 1] from --motor (comma list or .npy file) or --random.

    A command of another shape or with a value outside [-1, 1] is refused (not reshaped or
    clipped): the movement rendered is the one given.
    """
    if (args.motor is None) == (args.random is None):
        raise CommandError("give exactly one of --motor and --random")
    if args.random is not None:
        return np.random.default_rng(args.random).uniform(-1, 1, motor_dim)
    if args.motor.endswith((".npy", ".npz")):
        motor = _load_motor_file(Path(args.motor))
    else:
        try:
            motor = np.array([float(v) for v in args.motor.split(",")])
        except ValueError:
            raise CommandError(
                f"--motor must be comma-separated numbers, got {args.motor!r}") from None
    if motor.shape != (motor_dim,):
        raise CommandError(f"--motor must hold {motor_dim} values, shape ({motor_dim},); got "
                           f"shape {motor.shape}")
    if not np.isfinite(motor).all():
        raise CommandError(f"--motor holds a non-finite value at index "
                           f"{int(np.argmin(np.isfinite(motor)))}")
    outside = np.flatnonzero(np.abs(motor) > 1)
    if outside.size:
        raise CommandError(f"--motor values must be in [-1, 1], got {motor[outside[0]]:g} at "
                           f"index {outside[0]} ({outside.size} outside)")
    return motor


def _load_motor_file(path: Path) -> np.ndarray:
    """The float array of a .npy file (numpy.save), read without pickles."""
    if path.suffix == ".npz":
        raise CommandError(f"--motor takes a .npy file (numpy.save of one array), got {path}")
    if not path.is_file():
        raise CommandError(f"motor file not found: {path}")
    try:
        motor = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError):
        raise CommandError(f"{path} is not a .npy file of numbers (numpy.save); pickled "
                           "objects are not read") from None
    if not np.issubdtype(motor.dtype, np.number) or np.iscomplexobj(motor):
        raise CommandError(f"{path} holds {motor.dtype} values, expected real numbers")
    return motor.astype(float)


def cmd_render(args) -> int:
    env = _env(args, seed=args.seed)
    if not hasattr(env, "render_video"):
        raise CommandError(f"the {args.env!r} environment cannot render; use --env mujoco")
    motor = env.check_motor(parse_motor(args, env.motor_dim), batch=False)
    out = Path(args.out)
    size = (check_int(args.size, "--size", 2, MAX_RENDER_SIZE),) * 2
    check_int(args.fps, "--fps", 1, MAX_FPS)
    if out.suffix.lower() not in (".png", ".mp4", ".gif"):
        raise CommandError(f"--out must end in .mp4, .gif or .png, got {out.name!r}")
    frames = env.render_frames(motor, size=size)
    frames = frames if args.no_key else with_key(env, frames)
    if out.suffix.lower() == ".png":
        write_png(frames[-1], out)
    else:
        write_video(frames, out, fps=args.fps)
    print(f"wrote {out}")
    return 0


def cmd_evaluate(args) -> int:
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    if not models:
        raise CommandError(f"--models must name at least one of NN, LWLR, got {args.models!r}")
    if args.scene is not None and relink_scene(args.dir, args.scene):
        print(f"{args.dir}: its scene file is now {args.scene} (the same SHA-256)")
    competence = evaluate_trial(args.dir, n_goals=args.goals, models=models, force=args.force,
                                progress=not args.quiet)
    medians = competence.medians()
    print(f"median competence error in {args.dir} ({len(competence.goals)} goals x "
          f"{', '.join(competence.spaces)}; stored in competence.npz / competence.json)")
    print("iterations  " + "  ".join(f"{m:>8}" for m in competence.models))
    for size, row in zip(competence.iterations, medians, strict=True):
        print(f"{size:>10}  " + "  ".join(f"{v:8.4f}" for v in row))
    return 0


def cmd_sweep(args) -> int:
    if args.trial is not None or args.emit_slurm is not None:
        return _sweep_array(args)
    if args.workers is not None and args.workers < 1:
        raise CommandError(f"--workers must be >= 1, got {args.workers}")
    workers = args.workers or os.cpu_count() or 1
    try:
        result = sweep(args.file, args.out, workers=workers, scheduler=args.scheduler,
                       progress=not args.quiet, security=_security(args))
    except SweepInterrupted as interrupted:
        print(f"macob: {interrupted}", file=sys.stderr)
        return 130
    ran = len(result.results)
    meanwhile = (f", {result.meanwhile} finished by another process meanwhile"
                 if result.meanwhile else "")
    print(f"{result.done} of {result.total} trials finished in {result.out} ({result.skipped} "
          f"already done, {ran} run now{meanwhile}, {result.seconds:.0f} s)")
    if result.failures:
        label, message = next(iter(result.failures.items()))
        raise CommandError(f"{len(result.failures)} trial(s) failed, first {label}: {message}; "
                           "run the same command again to retry them")
    print(f"next: macob report {args.out}")
    return 0


def _sweep_array(args) -> int:
    """`--emit-slurm FILE` (the job array's script) or `--trial INDEX` (one array task)."""
    given = [o for o, v in (("--trial", args.trial), ("--emit-slurm", args.emit_slurm),
                            ("--scheduler", args.scheduler), ("--workers", args.workers))
             if v is not None]
    if len(given) > 1:
        raise CommandError(f"{given[0]} and {given[1]} do not go together: --emit-slurm writes "
                           "a job array whose tasks each run one --trial")
    if args.emit_slurm is not None:
        indices = emit_slurm(args.file, args.out, args.emit_slurm)
        print(f"wrote {args.emit_slurm}: a job array of {len(indices)} task(s), one per "
              f"unfinished trial; submit it with: sbatch {args.emit_slurm}")
        return 0
    spec, summary, ran = run_indexed_trial(args.file, args.out, args.trial)
    if not ran:
        print(f"{spec.label} is finished: left alone")
        return 0
    cells = " ".join(f"{k} {v}" for k, v in summary["cells"].items())
    errors = " ".join(f"{k} {v:.3f}" for k, v in summary["competence"].items())
    print(f"done {spec.label} (trial {args.trial}, seed {spec.seed}, "
          f"{summary['explore_seconds']:.0f} s): cells {cells}; median error {errors}")
    return 0


def _security(args):
    """A distributed Security from --tls-ca-file / --tls-cert / --tls-key, or None (Dask's
    configuration, distributed.comm.tls.*, applies)."""
    files = {"--tls-ca-file": args.tls_ca_file, "--tls-cert": args.tls_cert,
             "--tls-key": args.tls_key}
    if not any(files.values()):
        return None
    if args.scheduler is None:
        raise CommandError("--tls-ca-file, --tls-cert and --tls-key are for --scheduler")
    if not (args.tls_ca_file and args.tls_cert):
        raise CommandError("a TLS scheduler needs --tls-ca-file and --tls-cert (and --tls-key "
                           "unless the key is in the certificate file)")
    for option, file in files.items():
        if file and not Path(file).is_file():
            raise CommandError(f"{option}: file not found: {file}")
    try:
        from distributed.security import Security  # lazy: Dask only for a TLS scheduler
    except ImportError:
        raise MissingExtra("cluster", "--scheduler (a Dask cluster)") from None

    return Security(tls_ca_file=args.tls_ca_file, tls_client_cert=args.tls_cert,
                    tls_client_key=args.tls_key, require_encryption=True)


def cmd_report(args) -> int:
    if args.committed:
        print(f"statistics: {write_committed_statistics(args.dir, args.committed)}")
        return 0
    write_report(args.dir, video=not args.no_video)
    print(main_summary(args.dir))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="macob", description="Curiosity-driven tool-use discovery (IROS 2016) in MuJoCo.",
        formatter_class=HelpFormatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s {version()}")
    commands = parser.add_subparsers(
        dest="command", required=True,
        parser_class=functools.partial(_Parser, formatter_class=HelpFormatter))

    p = commands.add_parser("explore", help="run or resume one exploration trial")
    p.add_argument("--arch", required=True,
                   help=f"architecture: {', '.join(ARCHITECTURES)} (any letter case)")
    _add_env_options(p)
    p.add_argument("--iterations", type=int, required=True,
                   help="length of the trial (the paper: 100000)")
    p.add_argument("--seed", type=int, default=0, help="trial seed")
    p.add_argument("--out", required=True, type=_path,
                   help="trial directory (resumed if unfinished)")
    p.add_argument("--checkpoint-every", type=int, default=DEFAULT_CHECKPOINT_EVERY,
                   help="iterations between checkpoints")
    p.add_argument("--interest-form", default="code", choices=["code", "paper"],
                   help="learning progress as the original code or the paper's Eq. 2")
    p.add_argument("--regression", default="gram", choices=list(REGRESSIONS),
                   help="the LWLR model's regression route: gram, or pinv (the original's "
                        "literal formula)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--wait", action="store_true",
                   help="if another process writes --out, wait for it instead of refusing")
    p.set_defaults(func=cmd_explore)

    p = commands.add_parser("render", help="render one movement to .mp4 / .gif / .png")
    _add_env_options(p)
    p.set_defaults(env="mujoco")
    p.add_argument("--motor", help="comma-separated motor command, or a .npy file")
    p.add_argument("--random", type=int, metavar="SEED", help="a random motor command")
    p.add_argument("--seed", type=int, default=0, help="environment seed (animals, noise)")
    p.add_argument("--out", required=True, type=_path, help="output file: .mp4, .gif or .png")
    p.add_argument("--fps", type=int, default=25, help="frames per second of a video")
    p.add_argument("--size", type=int, default=480, help="frame width and height in pixels")
    p.add_argument("--no-key", action="store_true",
                   help="no colour key below the frame (what each colour and shape is)")
    p.set_defaults(func=cmd_render)

    p = commands.add_parser("evaluate", help="competence of one trial (Table II measure)")
    p.add_argument("dir", type=_path,
                   help="a finished trial directory; the results are stored in it")
    p.add_argument("--goals", type=int, default=1000,
                   help="how many of the 1,000 shared goals")
    p.add_argument("--models", default="NN,LWLR", help="exploitation models, comma-separated")
    p.add_argument("--force", action="store_true", help="recompute a stored result")
    p.add_argument("--scene", metavar="PATH",
                   help="the trial's scene file, when the trial or the file moved (its hash is "
                        "checked against config.json's)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_evaluate)

    p = commands.add_parser("sweep", help="run a study: every condition x trial, then evaluate")
    p.add_argument("file", type=_path,
                   help="conditions file (TOML), e.g. experiments/quick.toml")
    p.add_argument("--out", required=True, type=_path, help="sweep directory (re-run to resume)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a Dask cluster: scheduler address (tcp://host:8786) or "
                        "scheduler file")
    for option, what in (("--tls-ca-file", "CA certificate"), ("--tls-cert", "certificate"),
                         ("--tls-key", "private key")):
        p.add_argument(option, metavar="FILE",
                       help=f"TLS scheduler: this client's {what} (PEM), as for dask worker")
    p.add_argument("--trial", type=int, metavar="INDEX",
                   help="run only trial INDEX of the study (0-based, conditions in file order, "
                        "then trials), then evaluate it: one task of a job array")
    p.add_argument("--emit-slurm", metavar="FILE",
                   help="write FILE, an `sbatch --array` script with one task (--trial) per "
                        "unfinished trial, and exit")
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(func=cmd_sweep)

    p = commands.add_parser("report", help="tables, statistics, figures of a sweep directory")
    p.add_argument("dir", type=_path, help="a sweep directory (macob sweep --out DIR)")
    p.add_argument("--no-video", action="store_true", help="skip the tool-use video")
    p.add_argument("--committed", metavar="CONDITIONS",
                   help="DIR is a committed report: recompute its statistics from its "
                        "trials.csv (and goal_errors.npz) with its study's conditions file")
    p.set_defaults(func=cmd_report)
    return parser


def _check_seeds(args):
    for option in ("seed", "random"):
        value = getattr(args, option, None)
        if isinstance(value, int) and value < 0:
            raise CommandError(f"--{option} is a random seed: it must be a non-negative "
                               f"integer, got {value}")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        parser = build_parser()
        if not argv:
            parser.print_usage(sys.stderr)
            return 2
        args = parser.parse_args(argv)
        _check_seeds(args)
        return args.func(args)
    except TrialInterrupted as interrupted:
        print(f"macob: {interrupted}", file=sys.stderr)
        return interrupted.exit_code
    except KeyboardInterrupt:
        print("macob: interrupted", file=sys.stderr)
        return 130
    except (CommandError, ValueError, OSError, RuntimeError) as error:
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        print(f"macob: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
