"""Curiosity-driven modular exploration against goal-conditioned deep RL on one budget of
movements (`pip install 'macob[baselines]'`; docs/results/rl-baselines/).

    python -m macob.gym.baselines --out DIR [--movements 10000] [--rl-movements N]
                                  [--seeds 0 1 2 3 4] [--goals 200] [--methods ...]

Methods, each given `movements` movements of the 2-D world (the RL agents `rl-movements`, by
default the same; the explorers' checkpoints then give their competence at that budget), noise 0:

    RmB, M-NN-AMB, M-LWLR-AMB   one exploration trial per seed (reference env) serves every
                                target; competence by the NN inverse (RmB, M-NN-AMB) or the LWLR
                                inverse (M-LWLR-AMB) over the first k movements, as Table II
    SAC+HER                     Stable-Baselines3 SAC with `HerReplayBuffer` ("future", 4
                                goals) on `macob/ToolArmMovement-v0` (reference backend, sparse
                                reward, episodes of 10 movements), one run per target and seed
    PPO                         SB3 PPO on `macob/ToolArm-v0` (MuJoCo control steps, dense
                                reward; 50 control steps = one movement), one run per target

Targets: hand, stick1 (its end), magnetic1, hookloop1. Competence (the paper's protocol): the
first `goals` of the shared competence goals (`macob.evaluate.competence.competence_goals`,
uniform in [-1.5, 1.5]^2), one movement per goal from the scene's reset, noise-free, error the
L2 distance (m) from the goal to where the target ends; measured after 0, 25, 50, 75 and 100 %
of the budget. An RL policy answers a goal deterministically from the reset observation (PPO:
one 50-step episode). Training is single-threaded (torch 1 thread).

Each run stores DIR/runs/<method>/<target>-seed<k>.json (explorers: <method>/seed<k>.json, every
target) when it finishes, with its CPU time (s); finished runs are skipped, so the same command
resumes. Runs go explorers first, then SAC+HER and PPO seed by seed. A run is held by an exclusive
lock (`<run file>.lock`, macob.exploration.lock) while it trains: a second process started on the
same directory leaves it to its holder and goes on with the next, so processes with overlapping
seeds or methods never duplicate a run.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO, SAC, HerReplayBuffer
from stable_baselines3.common.base_class import BaseAlgorithm

from macob.atomic import read_json, write_json
from macob.dmp import N_STEPS
from macob.envs import Environment, make_env
from macob.evaluate.competence import LWLR_SETTINGS, checkpoint_iterations, competence_goals
from macob.exploration.lock import TrialLocked, trial_lock
from macob.exploration.trial import explore
from macob.gym.control import ToolArmEnv
from macob.learning import LWLRModel, NNModel, NotBootstrapped

TARGETS = ("hand", "stick1", "magnetic1", "hookloop1")
EXPLORERS = {"RmB": "NN", "M-NN-AMB": "NN", "M-LWLR-AMB": "LWLR"}
AGENTS = ("SAC+HER", "PPO")
FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)


@dataclass(frozen=True)
class SACSettings:
    """SAC + HER (rl-zoo's settings for the Fetch goal tasks; a smaller network and buffer)."""

    learning_rate: float = 1e-3
    gamma: float = 0.95
    tau: float = 0.05
    batch_size: int = 256
    buffer_size: int = 100_000  # >= the budget: nothing is dropped
    learning_starts: int = 1000
    net_arch: tuple[int, ...] = (256, 256)
    n_sampled_goal: int = 4
    max_movements: int = 10


@dataclass(frozen=True)
class PPOSettings:
    """PPO (SB3's defaults; dense reward)."""

    learning_rate: float = 3e-4
    n_steps: int = 2048
    batch_size: int = 64
    n_epochs: int = 10
    gamma: float = 0.99
    net_arch: tuple[int, ...] = (64, 64)


def single_thread() -> None:
    """One thread for torch and the BLAS of numpy's children (the command's training)."""
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[name] = "1"
    torch.set_num_threads(1)


def errors_of(target: str, motor: np.ndarray, goals: np.ndarray, env: Environment) -> np.ndarray:
    """(G,) distances (m) from goals (G, 2) to the target's final position under commands
    (G, 12), executed once each in `env`."""
    reached = env.execute_many(np.clip(motor, -1.0, 1.0))[:, env.layout.final_position(target)]
    return np.linalg.norm(reached - goals, axis=-1)


def explorer_run(arch: str, seed: int, movements: int, goals: np.ndarray) -> dict:
    """One exploration trial and its competence on every target: {"errors": {target: (C, G)}}."""
    env = make_env("reference")
    with tempfile.TemporaryDirectory() as out:
        trial = explore(arch=arch, env="reference", iterations=movements, seed=seed, out=out)
        motor, sensory = trial.motor.copy(), trial.sensory.copy()
    sizes = checkpoint_iterations(movements, FRACTIONS)
    errors = {}
    for t, target in enumerate(TARGETS):
        dims = env.layout.final_position(target)
        model = NNModel(12, 2) if EXPLORERS[arch] == "NN" else LWLRModel(12, 2, **LWLR_SETTINGS)
        loaded, rows = 0, []
        for c, size in enumerate(sizes):
            model.update_many(
                np.ascontiguousarray(motor[loaded:size]),
                np.ascontiguousarray(sensory[loaded:size][:, dims]),
            )
            loaded = size
            try:
                commands = model.inverse(goals)
            except NotBootstrapped:
                commands = np.random.default_rng([seed, t, c]).uniform(-1, 1, (len(goals), 12))
            rows.append(errors_of(target, commands, goals, env))
        errors[target] = rows
    return {"sizes": sizes, "errors": errors}


def sac_run(
    target: str, seed: int, movements: int, goals: np.ndarray, settings: SACSettings = SACSettings()
) -> dict:
    """SAC + HER on the movement env for one target: {"errors": {target: (C, G)}}."""
    env = gym.make(
        "macob/ToolArmMovement-v0",
        object=target,
        reward_type="sparse",
        max_movements=settings.max_movements,
    )
    model = SAC(
        "MultiInputPolicy",
        env,
        learning_rate=settings.learning_rate,
        gamma=settings.gamma,
        tau=settings.tau,
        batch_size=settings.batch_size,
        buffer_size=settings.buffer_size,
        learning_starts=settings.learning_starts,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={
            "n_sampled_goal": settings.n_sampled_goal,
            "goal_selection_strategy": "future",
        },
        policy_kwargs={"net_arch": list(settings.net_arch)},
        seed=seed,
        device="cpu",
    )
    evaluation = make_env("reference")
    probe = gym.make("macob/ToolArmMovement-v0", object=target).unwrapped
    obs = [probe.reset(options={"goal": goal})[0] for goal in goals]
    batch = {key: np.stack([o[key] for o in obs]) for key in obs[0]}
    return _train(
        model,
        movements,
        lambda: errors_of(target, model.predict(batch, deterministic=True)[0], goals, evaluation),
        target,
        1,
    )


def ppo_run(
    target: str, seed: int, movements: int, goals: np.ndarray, settings: PPOSettings = PPOSettings()
) -> dict:
    """PPO on the control-step env for one target (dense reward): {"errors": {target: (C, G)}}."""
    env = gym.make("macob/ToolArm-v0", object=target, reward_type="dense")
    model = PPO(
        "MultiInputPolicy",
        env,
        learning_rate=settings.learning_rate,
        n_steps=settings.n_steps,
        batch_size=settings.batch_size,
        n_epochs=settings.n_epochs,
        gamma=settings.gamma,
        policy_kwargs={"net_arch": list(settings.net_arch)},
        seed=seed,
        device="cpu",
    )
    evaluation = ToolArmEnv(object=target, max_steps=N_STEPS)

    def errors() -> np.ndarray:
        out = []
        for goal in goals:
            obs, _ = evaluation.reset(seed=0, options={"goal": goal})
            truncated = False
            while not truncated:
                action = model.predict(obs, deterministic=True)[0]
                obs, _, _, truncated, info = evaluation.step(action)
            out.append(info["distance"])
        return np.array(out)

    return _train(model, movements, errors, target, N_STEPS)


def _train(
    model: BaseAlgorithm,
    movements: int,
    errors: Callable[[], np.ndarray],
    target: str,
    steps_per_movement: int,
) -> dict:
    """Train `model` through the checkpoints of the budget, measuring `errors()` at each."""
    rows, sizes = [], []
    for size in checkpoint_iterations(movements, FRACTIONS):
        steps = size * steps_per_movement - model.num_timesteps
        if steps > 0:  # PPO learns whole rollouts: up to n_steps - 1 more steps
            model.learn(steps, reset_num_timesteps=model.num_timesteps == 0)
        sizes.append(model.num_timesteps / steps_per_movement)
        rows.append(errors())
    return {"sizes": sizes, "errors": {target: rows}}


def plan(seeds: Sequence[int]) -> list[tuple[str, str | None, int]]:
    """(method, target or None, seed) in run order: explorers, then SAC+HER and PPO per seed."""
    runs: list[tuple[str, str | None, int]] = [(arch, None, s) for s in seeds for arch in EXPLORERS]
    for s in seeds:
        runs += [(agent, target, s) for agent in AGENTS for target in TARGETS]
    return runs


def run_file(out: Path, method: str, target: str | None, seed: int) -> Path:
    """Where one run's result is stored."""
    name = f"seed{seed}.json" if target is None else f"{target}-seed{seed}.json"
    return out / "runs" / method / name


def run(method: str, target: str | None, seed: int, movements: int, n_goals: int) -> dict:
    """One run's result: sizes, errors {target: (C, G) floats}, CPU seconds, settings."""
    goals = competence_goals(n_goals)
    start = time.process_time()
    if method in EXPLORERS:
        result = explorer_run(method, seed, movements, goals)
        settings = {"env": "reference", "model": EXPLORERS[method]}
    elif target is None:
        raise ValueError(f"{method} runs need a target, one of {', '.join(TARGETS)}")
    elif method == "SAC+HER":
        result = sac_run(target, seed, movements, goals)
        settings = asdict(SACSettings()) | {"env": "macob/ToolArmMovement-v0"}
    else:
        result = ppo_run(target, seed, movements, goals)
        settings = asdict(PPOSettings()) | {"env": "macob/ToolArm-v0"}
    return {
        "method": method,
        "seed": seed,
        "movements": movements,
        "goals": n_goals,
        "sizes": result["sizes"],
        "errors": {k: np.asarray(v).round(6).tolist() for k, v in result["errors"].items()},
        "cpu_seconds": time.process_time() - start,
        "settings": settings,
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m macob.gym.baselines", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--out", type=Path, required=True, help="results directory")
    parser.add_argument("--movements", type=int, default=10_000, help="budget per run")
    parser.add_argument(
        "--rl-movements",
        type=int,
        default=None,
        help="budget of the RL runs (default: --movements)",
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--goals", type=int, default=200, help="competence goals (<= 1000)")
    parser.add_argument(
        "--methods",
        nargs="+",
        default=[*EXPLORERS, *AGENTS],
        choices=[*EXPLORERS, *AGENTS],
        help="only these methods' runs (one process per subset runs them side by side)",
    )
    args = parser.parse_args(argv)
    rl_movements = args.movements if args.rl_movements is None else args.rl_movements
    if min(args.movements, rl_movements) < 4 or not 1 <= args.goals <= 1000 or min(args.seeds) < 0:
        print(
            f"error: --movements and --rl-movements must be >= 4 (got {args.movements}, "
            f"{rl_movements}), --goals in 1..1000 (got {args.goals}), --seeds >= 0 (got "
            f"{args.seeds})",
            file=sys.stderr,
        )
        return 2
    single_thread()
    for method, target, seed in plan(args.seeds):
        if method not in args.methods:
            continue
        path = run_file(args.out, method, target, seed)
        movements = args.movements if method in EXPLORERS else rl_movements
        if _finished(path, movements):
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            with trial_lock(path, wait=False):
                if _finished(path, movements):  # by another process while this one ran others
                    continue
                result = run(method, target, seed, movements, args.goals)
                write_json(path, result)
        except TrialLocked as locked:
            print(f"{method} {target or 'all'} seed {seed}: left to {locked.holder}", flush=True)
            continue
        print(
            f"{method} {target or 'all'} seed {seed}: {result['cpu_seconds']:.0f} CPU s", flush=True
        )
    return 0


def _finished(path: Path, movements: int) -> bool:
    """Whether the run stored at `path` exists with this budget."""
    return path.is_file() and read_json(path)["movements"] == movements


if __name__ == "__main__":
    sys.exit(main())
