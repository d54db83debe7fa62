"""The `macob` command: explore, render, and the study commands evaluate, sweep (macob.cli_sweep),
report, status, compare."""

from __future__ import annotations

import argparse
import os
import select
import sys
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from macob import version
from macob.atomic import write_text
from macob.cli_inputs import CommandError, check_seeds, parse_motor
from macob.cli_sweep import cmd_sweep
from macob.envs import BACKENDS, Environment, make_env
from macob.envs.render import write_png, write_video
from macob.evaluate.competence import evaluate_trial
from macob.evaluate.exploration import TABLE_SPACES, exploration_cells
from macob.exploration.architectures import ARCHITECTURES
from macob.exploration.config import REGRESSIONS, TrialConfig, default
from macob.exploration.relink import relink_scene
from macob.exploration.trial import TrialInterrupted, explore
from macob.exploration.trialdir import TrialDir, TrialStatus
from macob.limits import MAX_FPS, MAX_RENDER_SIZE, check_int
from macob.report import main_summary, write_committed_statistics, write_report
from macob.report.compare import compare_studies, compare_within, comparison_csv, comparison_table
from macob.report.key import with_key
from macob.sweep_status import status_lines, sweep_status


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends in "(default: ...)", except required ones, flags and options
    whose default is None (their help says what happens without them)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.required or action.default is None or action.default is False:
            return action.help
        if isinstance(action.default, list | tuple):  # as typed: "A B", not "['A', 'B']"
            return f"{action.help} (default: {' '.join(map(str, action.default))})"
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (exit code 2), its help formatted by
    HelpFormatter."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **{"formatter_class": HelpFormatter, **kwargs})

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _path(text: str) -> str:
    """A path argument: an empty one would silently mean the current directory."""
    if not text:
        raise argparse.ArgumentTypeError("must name a file or directory, got ''")
    return text


def _add_env_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", default=default("env"), help=f"environment: {', '.join(BACKENDS)}")
    parser.add_argument(
        "--noise",
        type=float,
        default=default("noise"),
        help="stick-angle noise std in units of pi; the paper's noisy condition is 0.1",
    )
    parser.add_argument("--dmp", default=default("dmp"), help="DMP basis variant: A, B or G")
    parser.add_argument(
        "--scene",
        metavar="PATH",
        help="an MJCF scene file (docs/scenes.md) or a shipped scene name; "
        "default: the environment's own scene",
    )


def _env(args: argparse.Namespace, **options: Any) -> Environment:
    """The environment of --env, --noise, --dmp and --scene."""
    scene = {} if args.scene is None else {"scene": args.scene}
    return make_env(args.env, noise=args.noise, dmp=args.dmp, **scene, **options)


def cmd_explore(args: argparse.Namespace) -> int:
    config = TrialConfig(
        arch=args.arch,
        env=args.env,
        noise=args.noise,
        dmp=args.dmp,
        scene=args.scene,
        iterations=args.iterations,
        seed=args.seed,
        checkpoint_every=args.checkpoint_every,
        interest_form=args.interest_form,
        sigma_ratio=args.sigma_ratio,
        regression=args.regression,
    )
    found = TrialDir(args.out)
    status, before = found.status(config), found.store.committed()
    trial = explore(config, out=args.out, progress=not args.quiet, wait=args.wait)
    cells = {
        name: exploration_cells(trial.layout.project(trial.sensory, name)) for name in TABLE_SPACES
    }
    counts = np.bincount(trial.module_index, minlength=len(trial.module_names))
    top = np.argsort(-counts)[:5]
    if status is TrialStatus.EXPLORED:
        print(f"{trial.path} holds a finished trial: left alone")
    elif status is TrialStatus.PARTIAL and before:
        print(f"resumed from iteration {before}")
    print(
        f"{trial.config['arch']} on {trial.config['env']['env']}: {trial.iterations} "
        f"iterations in {trial.path}"
    )
    print("cells reached: " + ", ".join(f"{k} {v}" for k, v in cells.items()))
    print(
        "most chosen modules: "
        + ", ".join(f"{trial.module_names[i]} {counts[i] / trial.iterations:.0%}" for i in top)
    )
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    env: Any = _env(args, seed=args.seed)  # render_frames where it renders (macob.envs.render)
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


def cmd_evaluate(args: argparse.Namespace) -> int:
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    if not models:
        raise CommandError(f"--models must name at least one of NN, LWLR, got {args.models!r}")
    if args.scene is not None and relink_scene(args.dir, args.scene):
        print(f"{args.dir}: its scene file is now {args.scene} (the same SHA-256)")
    competence = evaluate_trial(
        args.dir, n_goals=args.goals, models=models, force=args.force, progress=not args.quiet
    )
    medians = competence.medians()
    print(
        f"median competence error in {args.dir} ({len(competence.goals)} goals x "
        f"{', '.join(competence.spaces)}; stored in competence.npz / competence.json)"
    )
    print("iterations  " + "  ".join(f"{m:>8}" for m in competence.models))
    for size, row in zip(competence.iterations, medians, strict=True):
        print(f"{size:>10}  " + "  ".join(f"{v:8.4f}" for v in row))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    if args.committed:
        print(f"statistics: {write_committed_statistics(args.dir, args.committed)}")
        return 0
    write_report(args.dir, video=not args.no_video)
    print(main_summary(args.dir))
    return 0


def cmd_status(args: argparse.Namespace) -> int:
    print("\n".join(status_lines(sweep_status(args.dir))))
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    if (args.b is None) != args.within:
        raise ValueError("compare: give two report directories, or one with --within")
    if args.within and (args.paired or args.labels is not None):
        raise ValueError(
            "compare --within: its pairs are one study's conditions (first vs "
            "second): --paired and --labels do not apply"
        )
    if args.within:
        rows, first, second = compare_within(args.a), "first", "second"
    else:
        rows = compare_studies(args.a, args.b, paired=args.paired)
        first, second = args.labels or ("A", "B")
    print(comparison_table(rows, (first, second)), end="")
    if args.out:
        write_text(Path(args.out), comparison_csv(rows))
        print(f"comparison: {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="macob",
        description="Curiosity-driven tool-use discovery (IROS 2016) in MuJoCo.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {version()}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = commands.add_parser("explore", help="run or resume one exploration trial")
    p.add_argument(
        "--arch", required=True, help=f"architecture: {', '.join(ARCHITECTURES)} (any letter case)"
    )
    _add_env_options(p)
    p.add_argument(
        "--iterations", type=int, required=True, help="length of the trial (the paper: 100000)"
    )
    p.add_argument("--seed", type=int, default=default("seed"), help="trial seed")
    p.add_argument(
        "--out", required=True, type=_path, help="trial directory (resumed if unfinished)"
    )
    p.add_argument(
        "--checkpoint-every",
        type=int,
        default=default("checkpoint_every"),
        help="iterations between checkpoints",
    )
    p.add_argument(
        "--interest-form",
        default=default("interest_form"),
        choices=["code", "paper"],
        help="learning progress as the original code or the paper's Eq. 2",
    )
    p.add_argument(
        "--sigma-ratio",
        type=float,
        default=default("sigma_ratio"),
        help="exploration noise std / motor range",
    )
    p.add_argument(
        "--regression",
        default=default("regression"),
        choices=REGRESSIONS,
        help="the LWLR models' least squares: normal equations (gram) or a pseudo-inverse (pinv)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--wait",
        action="store_true",
        help="if another process writes --out, wait for it instead of refusing",
    )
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
    p.add_argument(
        "--no-key",
        action="store_true",
        help="no colour key below the frame (what each colour and shape is)",
    )
    p.set_defaults(func=cmd_render)

    p = commands.add_parser("evaluate", help="competence of one trial (Table II measure)")
    p.add_argument(
        "dir", type=_path, help="a finished trial directory; the results are stored in it"
    )
    p.add_argument("--goals", type=int, default=1000, help="how many of the 1,000 shared goals")
    p.add_argument("--models", default="NN,LWLR", help="exploitation models, comma-separated")
    p.add_argument("--force", action="store_true", help="recompute a stored result")
    p.add_argument(
        "--scene",
        metavar="PATH",
        help="the trial's scene file, when the trial or the file moved (its hash is "
        "checked against config.json's)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_evaluate)

    p = commands.add_parser("sweep", help="run a study: every condition x trial, then evaluate")
    p.add_argument("file", type=_path, help="conditions file (TOML), e.g. experiments/quick.toml")
    p.add_argument("--out", required=True, type=_path, help="sweep directory (re-run to resume)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default: the number of cores)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster: scheduler address (tcp://host:8786) or scheduler file",
    )
    for option, what in (
        ("--tls-ca-file", "CA certificate"),
        ("--tls-cert", "certificate"),
        ("--tls-key", "private key"),
    ):
        p.add_argument(
            option,
            metavar="FILE",
            help=f"TLS scheduler: this client's {what} (PEM), as for dask worker",
        )
    p.add_argument(
        "--trial",
        type=int,
        metavar="INDEX",
        help="run only trial INDEX of the study (0-based, conditions in file order, "
        "then trials), then evaluate it: one task of a job array",
    )
    p.add_argument(
        "--emit-slurm",
        metavar="FILE",
        help="write FILE, an `sbatch --array` script with one task (--trial) per "
        "unfinished trial, and exit",
    )
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(func=cmd_sweep)

    p = commands.add_parser("report", help="tables, statistics, figures of a sweep directory")
    p.add_argument("dir", type=_path, help="a sweep directory (macob sweep --out DIR)")
    p.add_argument("--no-video", action="store_true", help="skip the tool-use video")
    p.add_argument(
        "--committed",
        metavar="CONDITIONS",
        help="DIR is a committed report: recompute its statistics from its "
        "trials.csv (and goal_errors.npz) with its study's conditions file",
    )
    p.set_defaults(func=cmd_report)

    p = commands.add_parser("status", help="what a sweep directory holds now, and the time left")
    p.add_argument("dir", type=_path, help="a sweep directory (macob sweep --out DIR)")
    p.set_defaults(func=cmd_status)

    p = commands.add_parser(
        "compare", help="two studies' conditions side by side, the trial as the unit"
    )
    p.add_argument("a", type=_path, help="a report directory (holding trials.csv)")
    p.add_argument("b", type=_path, nargs="?", help="the report directory it is compared with")
    p.add_argument(
        "--labels", nargs=2, metavar=("A", "B"), help="the two studies' names (default: A B)"
    )
    p.add_argument(
        "--paired",
        action="store_true",
        help="only the trials both studies ran with the same seed, tested as pairs",
    )
    p.add_argument(
        "--within",
        action="store_true",
        help="A's own conditions, every two at the same noise (which explores most)",
    )
    p.add_argument("--out", type=_path, help="also write the rows to this CSV file")
    p.set_defaults(func=cmd_compare)
    return parser


def _stdout_closed() -> bool:
    """Whether stdout's reader has gone (a pipe without reader polls POLLERR); if so, stdout
    is pointed at /dev/null so that the interpreter's final flush stays quiet."""
    poller = select.poll()
    poller.register(sys.stdout.fileno(), select.POLLOUT)
    if not any(events & select.POLLERR for _, events in poller.poll(0)):
        return False
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return True


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        parser = build_parser()
        if not argv:
            parser.print_usage(sys.stderr)
            return 2
        args = parser.parse_args(argv)
        check_seeds(args)
        return args.func(args)
    except TrialInterrupted as interrupted:
        print(f"macob: {interrupted}", file=sys.stderr)
        return interrupted.exit_code
    except KeyboardInterrupt:
        print("macob: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError as error:
        if not _stdout_closed():
            print(f"macob: error: {error}", file=sys.stderr)
            return 2
        return 141  # the reader of stdout left (`macob compare ... | head`): stop as `cat` does
    except (CommandError, ValueError, OSError, RuntimeError) as error:
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        print(f"macob: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
