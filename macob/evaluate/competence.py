"""Competence evaluation, Table II (spec 5.2): how well a trial's database reaches fixed goals.

One shared set of 1,000 goals, uniform in [-1.5, 1.5]^2, drawn once from `GOALS_SEED` (shipped
as experiments/competence_goals.csv; `competence_goals()` regenerates it bit-identically, so an
installed package needs no data file). The same goals serve every space. For a trial and each
checkpoint (fractions of its iterations, default 0, 25, 50, 75, 100 %), an NN and an LWLR
(L-BFGS-B) inverse model over the first k (m, s) pairs, on the final-position dims of
`magnetic1` and `hookloop1`, give one motor command per goal; each is executed once in the
noise-free environment (even for a noisy trial) and the error is the L2 distance between the
goal and the reached final position. With an empty (or too small) database the command is
uniform random.

    competence_goals(n, dim=2)       (n, dim) the shared goals (the first n of them)
    evaluate_competence(trial, ...)  -> Competence: errors (checkpoints, models, spaces, goals)
    evaluate_trial(dir, ...)         the same, stored atomically in the trial directory
    load_competence(dir)             what `evaluate_trial` stored, or None
"""

from __future__ import annotations

import json
import time
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict

import numpy as np
from tqdm import tqdm

from macob.atomic import (
    DamagedRecordError,
    check_object,
    read_json,
    save_npz,
    write_json,
    write_text,
)
from macob.envs import Environment, make_env
from macob.exploration.store import Trial, load_trial
from macob.learning import MODELS, LWLRModel, NNModel, NotBootstrapped
from macob.scene import resolve_scene

GOALS_SEED = 20160228  # the day the paper's runs started
N_GOALS = 1000
GOAL_BOUND = 1.5
SPACES = ("magnetic1", "hookloop1")
CHECKPOINTS = (0.0, 0.25, 0.5, 0.75, 1.0)


class LWLRSettings(TypedDict):
    """The LWLR exploitation model's settings (`LWLRModel` keywords)."""

    k: int
    sigma: float
    maxfun: int


LWLR_SETTINGS: LWLRSettings = {"k": 10, "sigma": 0.1, "maxfun": 200}
RESULT_FILE = "competence.npz"
SUMMARY_FILE = "competence.json"
GOALS_FILE = "competence_goals.csv"
# Bump when the evaluation procedure changes: stored results of another version are recomputed.
EVALUATION_VERSION = 1


def competence_goals(n: int = N_GOALS, dim: int = 2) -> np.ndarray:
    """The shared competence goals, (n, dim) uniform in [-1.5, 1.5]^dim (the first n of 1,000).

    dim is the scene's spatial dimension (the final position of an object): the 2-D set is the
    one shipped in experiments/; other dimensions have their own fixed draw.
    """
    if not 1 <= n <= N_GOALS:
        raise ValueError(f"the shared goal set holds {N_GOALS} goals; asked for {n}")
    rng = np.random.default_rng(GOALS_SEED if dim == 2 else [GOALS_SEED, dim])
    return rng.uniform(-GOAL_BOUND, GOAL_BOUND, size=(N_GOALS, dim))[:n]


def goals_csv(goals: np.ndarray) -> str:
    """The goals as CSV text (header x,y; shortest repr, so it reads back bit-identically)."""
    return "x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in np.asarray(goals, dtype=float).tolist())


def read_goals_csv(path: str | Path) -> np.ndarray:
    """Goals (n, 2) from a CSV file written by `goals_csv`."""
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def write_goals_file(path: str | Path) -> Path:
    """Write the shared 1,000 goals to `path` (how experiments/competence_goals.csv is made)."""
    return write_text(Path(path), goals_csv(competence_goals()))


def checkpoint_iterations(total: int, fractions: Sequence[float] = CHECKPOINTS) -> list[int]:
    """Database sizes of the checkpoints: round(fraction * total) for each fraction."""
    return [int(round(f * total)) for f in fractions]


@dataclass
class Competence:
    """Competence errors of one trial.

    iterations: (C,) database size at each checkpoint
    goals: (G, dim) the goals, shared by the spaces (dim: the scene's, 2 or 3)
    motor: (C, M, S, G, motor_dim) the commands executed (after clipping)
    reached: (C, M, S, G, dim) the final position reached in each space
    errors: (C, M, S, G) L2 distance goal - reached, raw units
    models, spaces: names along the M and S axes
    settings: what defines the evaluation (compared before reusing a stored result)
    """

    iterations: np.ndarray
    goals: np.ndarray
    motor: np.ndarray
    reached: np.ndarray
    errors: np.ndarray
    models: tuple[str, ...]
    spaces: tuple[str, ...]
    settings: dict[str, Any]

    def medians(self) -> np.ndarray:
        """(C, M) median error pooled over spaces and goals."""
        c, m = self.errors.shape[:2]
        return np.median(self.errors.reshape(c, m, -1), axis=2)


def evaluation_settings(
    config: dict, n_goals: int, models: Sequence[str], checkpoints: Sequence[float]
) -> dict[str, Any]:
    """What defines an evaluation of the trial whose configuration is `config`."""
    env = config["env"]
    return {
        "version": EVALUATION_VERSION,
        "goals": int(n_goals),
        "goals_seed": GOALS_SEED,
        "models": list(models),
        "spaces": list(SPACES),
        "checkpoints": [float(f) for f in checkpoints],
        "trial_iterations": int(config["iterations"]),
        "env": {
            "env": env["env"],
            "noise": 0.0,
            "dmp": env["dmp"],
            "scene": env.get("scene_sha256", env["scene"]),
        },  # a file by its hash
        "lwlr": dict(LWLR_SETTINGS),
    }


def _make_model(name: str, motor_dim: int, dim: int) -> NNModel | LWLRModel:
    if name == "NN":
        return NNModel(motor_dim, dim)
    if name == "LWLR":
        return LWLRModel(motor_dim, dim, **LWLR_SETTINGS)
    raise ValueError(f"unknown exploitation model {name!r}; valid models: {', '.join(MODELS)}")


def evaluation_env(config: dict, trial_dir: str | Path) -> Environment:
    """The noise-free environment of a trial's configuration (same backend, DMP and scene)."""
    env = config["env"]
    scene = resolve_scene(env, trial_dir)
    options = {} if scene == "tool_arm_2d" else {"scene": scene}
    return make_env(env["env"], noise=0.0, dmp=env["dmp"], seed=int(config["seed"]), **options)


def _execute(env: Environment, motor: np.ndarray) -> np.ndarray:
    """Sensory vectors (n, dim) of commands (n, motor_dim), each distinct command run once."""
    unique, inverse = np.unique(motor, axis=0, return_inverse=True)
    return env.execute_many(unique)[inverse.ravel()]


def evaluate_competence(
    trial: Trial,
    n_goals: int = N_GOALS,
    models: Sequence[str] = MODELS,
    checkpoints: Sequence[float] = CHECKPOINTS,
    env: Environment | None = None,
    goals: np.ndarray | None = None,
    progress: bool = False,
) -> Competence:
    """Competence errors of a loaded trial (`macob.load_trial`) at its checkpoints.

    n_goals: how many of the shared goals (ignored when `goals` (G, dim) is given)
    models: exploitation models, a subset of ("NN", "LWLR")
    checkpoints: increasing fractions of the trial's configured iterations
    env: the environment to execute in (default: the trial's, noise-free)
    """
    for name in models:
        if name not in MODELS:
            raise ValueError(
                f"unknown exploitation model {name!r}; valid models: {', '.join(MODELS)}"
            )
    dims = {space: trial.layout.final_position(space) for space in SPACES}
    dim = len(dims[SPACES[0]])
    goals = competence_goals(n_goals, dim) if goals is None else np.asarray(goals, dtype=float)
    if goals.ndim != 2 or goals.shape[1] != dim:
        raise ValueError(f"goals must have shape (n, {dim}), got {goals.shape}")
    sizes = checkpoint_iterations(trial.config["iterations"], checkpoints)
    if list(sizes) != sorted(sizes):
        raise ValueError(f"checkpoints must be increasing fractions, got {list(checkpoints)}")
    if sizes and sizes[-1] > trial.iterations:
        raise ValueError(
            f"{trial.path}: the trial has {trial.iterations} of its "
            f"{trial.config['iterations']} iterations; finish it before evaluating "
            "(run the same explore or sweep command again)"
        )
    env = evaluation_env(trial.config, trial.path) if env is None else env
    motor_dim = trial.motor.shape[1]
    seed = int(trial.config["seed"])
    shape = (len(sizes), len(models), len(SPACES), len(goals))
    motor = np.empty(shape + (motor_dim,))
    reached = np.empty(shape + (dim,))
    bar = None
    if progress:
        bar = tqdm(
            total=len(sizes) * len(models) * len(SPACES),
            unit="eval",
            desc=f"competence {Path(trial.path).name}",
        )
    for mi, name in enumerate(models):
        for si, space in enumerate(SPACES):
            model, loaded = _make_model(name, motor_dim, dim), 0
            for ci, size in enumerate(sizes):
                model.update_many(
                    np.ascontiguousarray(trial.motor[loaded:size]),
                    np.ascontiguousarray(trial.sensory[loaded:size][:, dims[space]]),
                )
                loaded = size
                rng = np.random.default_rng([seed, ci, mi, si])
                try:
                    commands = model.inverse(goals)
                except NotBootstrapped:
                    commands = rng.uniform(-1.0, 1.0, (len(goals), motor_dim))
                motor[ci, mi, si] = np.clip(commands, -1.0, 1.0)
                if bar is not None:
                    bar.update()
    sensory = _execute(env, motor.reshape(-1, motor_dim)).reshape(shape + (-1,))
    for si, space in enumerate(SPACES):
        reached[:, :, si] = sensory[:, :, si][..., dims[space]]
    errors = np.linalg.norm(reached - goals, axis=-1)
    if bar is not None:
        bar.close()
    return Competence(
        iterations=np.array(sizes),
        goals=goals,
        motor=motor,
        reached=reached,
        errors=errors,
        models=tuple(models),
        spaces=SPACES,
        settings=evaluation_settings(trial.config, len(goals), models, checkpoints),
    )


def save_competence(path: str | Path, competence: Competence, seconds: float | None = None) -> None:
    """Store a result in a trial directory: competence.npz (arrays) + competence.json (medians)."""
    path = Path(path)
    save_npz(
        path / RESULT_FILE,
        iterations=competence.iterations,
        goals=competence.goals,
        motor=competence.motor,
        reached=competence.reached,
        errors=competence.errors,
        models=np.array(competence.models),
        spaces=np.array(competence.spaces),
        settings=np.array(json.dumps(competence.settings, sort_keys=True)),
    )
    medians = competence.medians()
    write_json(
        path / SUMMARY_FILE,
        {
            "settings": competence.settings,
            "seconds": seconds,
            "iterations": competence.iterations.tolist(),
            "median_error": {
                name: medians[:, i].tolist() for i, name in enumerate(competence.models)
            },
        },
    )


def load_competence(path: str | Path) -> Competence | None:
    """The result stored in a trial directory, or None when there is none.

    A damaged file raises ValueError naming it.
    """
    file = Path(path) / RESULT_FILE
    if not file.is_file():
        return None
    try:
        with np.load(file, allow_pickle=False) as data:
            return Competence(
                iterations=data["iterations"],
                goals=data["goals"],
                motor=data["motor"],
                reached=data["reached"],
                errors=data["errors"],
                models=tuple(str(v) for v in data["models"]),
                spaces=tuple(str(v) for v in data["spaces"]),
                settings=json.loads(str(data["settings"])),
            )
    except (ValueError, OSError, EOFError, KeyError, zipfile.BadZipFile) as error:
        raise ValueError(
            f"{file} is damaged (not a readable .npz: {type(error).__name__}); "
            f"recompute it with "
            f"`macob evaluate {path} --force`"
        ) from None


def stored_settings(path: str | Path) -> dict | None:
    """The settings of the stored result (read from the small summary), or None (also when
    the summary is damaged: the result is recomputed)."""
    file = Path(path) / SUMMARY_FILE
    if not file.is_file() or not (Path(path) / RESULT_FILE).is_file():
        return None
    try:
        return read_json(file, check_object).get("settings")
    except DamagedRecordError:
        return None


def evaluate_trial(
    path: str | Path,
    n_goals: int = N_GOALS,
    models: Sequence[str] = MODELS,
    checkpoints: Sequence[float] = CHECKPOINTS,
    force: bool = False,
    progress: bool = False,
) -> Competence:
    """Evaluate the trial in `path` and store the result there; a stored result with the same
    settings is returned as is (unless force)."""
    trial = load_trial(path)
    wanted = evaluation_settings(trial.config, n_goals, models, checkpoints)
    if not force and stored_settings(path) == wanted:
        stored = load_competence(path)
        if stored is not None:
            return stored
    start = time.perf_counter()
    competence = evaluate_competence(trial, n_goals, models, checkpoints, progress=progress)
    save_competence(path, competence, seconds=time.perf_counter() - start)
    return competence
