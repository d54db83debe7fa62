"""The trial runner: one architecture on one environment for N iterations, safe on disk.

Reproducible: the trial's seed spawns two Generators, one for the explorer and one for the
environment, and nothing else is random. Resumable: every `checkpoint_every` iterations the new
arrays and the RNG states are committed atomically; running the same trial again rebuilds the
explorer from the arrays (models, bootstrap flags and interests are replayed exactly) and
continues bit-identically; a finished trial asked for more iterations continues the same way.
Ctrl-C or SIGTERM ends the trial at the next whole iteration and commits it before leaving
(macob.exploration.stop); one process at a time writes a trial directory (macob.exploration.lock);
damaged chunks are recomputed (macob.exploration.store). A trial uses one core:
BLAS threads are limited to one while it runs (many small matrix products thrash otherwise).
"""

from __future__ import annotations

import contextlib
import os
import platform
import signal
import sys
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from macob import __version__
from macob.envs import Environment, make_env, upgrade_config
from macob.exploration.architectures import Explorer
from macob.exploration.config import TrialConfig, with_added_keys
from macob.exploration.lock import trial_lock
from macob.exploration.state import TrialState
from macob.exploration.stop import Stopped, StopSignals
from macob.exploration.store import DamagedTrialError, Trial, TrialStore, load_trial, trial_of
from macob.learning._blas import blas_kernels
from macob.scene import scene_record

PACKAGES = ("macob", "numpy", "scipy", "scikit-learn", "mujoco", "dm-control")
# Keys of the configuration that do not change the trial's results. The first N iterations of a
# trial do not depend on its length, so "iterations" only says how far to go (a longer run
# continues the stored trial; explore() refuses one shorter than what is stored).
NEUTRAL_KEYS = ("versions", "checkpoint_every", "iterations")


class TrialConfigError(ValueError):
    """The requested trial conflicts with what the directory holds."""


class TrialInterrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C) or SIGTERM during a trial; the whole iterations done were committed and
    the trial can be resumed. exit_code: 128 + the signal number (130, 143)."""

    def __init__(self, path: Path, iterations: int, signum: int = signal.SIGINT) -> None:
        super().__init__(
            f"interrupted by {signal.Signals(signum).name}: {iterations} iterations "
            f"saved in {path}; run the same command again to resume"
        )
        self.path, self.iterations, self.exit_code = path, iterations, 128 + signum


def versions() -> dict[str, str]:
    """The versions of Python and of PACKAGES that run a trial, and the BLAS kernels (`blas`:
    LWLR trials are bit-reproducible only on the same ones); macob run from a source tree
    without installing it is its `__version__` marked "(source tree)"."""
    found = {"python": platform.python_version(), "blas": blas_kernels()}
    for package in PACKAGES:
        try:
            found[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            found[package] = (
                f"{__version__} (source tree)" if package == "macob" else "not installed"
            )
    return found


def resolve_env(
    env: str | Environment | None, noise: float | None, dmp: str | None
) -> Environment | str:
    """An Environment instance as given (then noise and dmp must not be), or a backend name."""
    if isinstance(env, Environment):
        if noise is not None or dmp is not None:
            raise ValueError(
                "noise and dmp are set on the environment instance; do not pass them to explore()"
            )
        return env
    return "reference" if env is None else env


def check_writable(out: Path) -> None:
    """Refuse an output directory that cannot be created or written, before writing anything."""
    probe = out
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(
            f"cannot write the trial directory {out}: {probe} is not a writable directory"
        )


def trial_record(config: TrialConfig, env: Environment, explorer: Explorer, out: Path) -> dict:
    """A trial's config.json: `config.to_json()`, the environment's record (`Environment.config`,
    its scene as `scene_record` relative to the trial directory), the explorer's modules, the
    dimensions and the versions."""
    record = config.to_json()
    record["env"] = record["env"] | env.config() | scene_record(env.scene.path, out)
    return record | {
        "modules": explorer.module_names,
        "motor_dim": env.motor_dim,
        "sensory_dim": env.sensory_dim,
        "versions": versions(),
    }


def config_conflicts(stored: dict, wanted: dict) -> list[str]:
    """How a stored config.json differs from the `wanted` one in what changes results: one
    "key stored-value (wanted value)" per differing key of either, the environment's keys by
    their own names ("noise 0.0 (wanted 0.1)"); a key older files lack means its
    `ADDED_KEYS` value, and the environments read as today's code writes them
    (`upgrade_config`: the semantics version); NEUTRAL_KEYS never differ, nor the scene's path
    when both name a scene file by its hash."""
    have = _flat(_upgraded(with_added_keys(stored)))
    want = _flat(_upgraded(with_added_keys(wanted)))
    keys = (set(have) | set(want)) - set(NEUTRAL_KEYS)
    if "scene_sha256" in have and "scene_sha256" in want:
        keys.discard("scene")
    return [
        f"{k} {have.get(k)!r} (wanted {want.get(k)!r})"
        for k in sorted(keys)
        if have.get(k) != want.get(k)
    ]


def _upgraded(config: dict) -> dict:
    """A trial configuration with its environment's record as today's code writes it."""
    env = config.get("env")
    return config | {"env": upgrade_config(env)} if isinstance(env, dict) else config


def _flat(config: dict) -> dict:
    """A trial configuration with its environment's config (`Environment.config`) inlined."""
    env = config.get("env")
    return {k: v for k, v in config.items() if k != "env"} | (
        env if isinstance(env, dict) else {"env": env}
    )


def explore(
    arch: str | TrialConfig,
    env: str | Environment | None = None,
    iterations: int | None = None,
    seed: int | None = None,
    out: str | Path | None = None,
    noise: float | None = None,
    dmp: str | None = None,
    checkpoint_every: int | None = None,
    interest_form: str | None = None,
    sigma_ratio: float | None = None,
    regression: str | None = None,
    progress: bool | Callable[[int], None] = False,
    wait: bool = False,
) -> Trial:
    """Run (or resume, extend, heal, or just load) one trial and return it.

    arch: the trial's TrialConfig, or a paper architecture name ("RmB", ..., "M-LWLR-AMB")
        with the other settings as keywords (a TrialConfig's defaults for those not given)
    env: a backend name ("reference", "mujoco", ...), or an Environment instance (used as
        given: its name, noise and DMP variant are the trial's)
    out: the trial directory (required); a finished trial there is loaded and left alone, an
        unfinished one with the same configuration is resumed, a finished one asked for more
        iterations is continued (as if run to the new length from the start), one holding more
        iterations than asked or another configuration is refused; damaged chunks are dropped
        with the chunks after them and recomputed
    wait: if another process writes `out`, wait for it (else TrialLocked names it)
    progress: True for a progress bar, or a function of the iteration count (see `run`)
    """
    settings = {
        "iterations": iterations,
        "seed": seed,
        "noise": noise,
        "dmp": dmp,
        "checkpoint_every": checkpoint_every,
        "interest_form": interest_form,
        "sigma_ratio": sigma_ratio,
        "regression": regression,
    }
    given: dict[str, Any] = {key: value for key, value in settings.items() if value is not None}
    instance = None
    if isinstance(arch, TrialConfig):
        if given or env is not None:
            raise ValueError(
                f"explore() takes a TrialConfig or keyword settings, not both "
                f"(got {', '.join(given) or 'env'} beside the TrialConfig)"
            )
        config = arch
    else:
        resolved = resolve_env(env, noise, dmp)
        if isinstance(resolved, Environment):
            instance, resolved = resolved, resolved.name
            given |= {"noise": instance.noise, "dmp": instance.dmp}
        config = TrialConfig(arch=arch, env=resolved, **given)
    if out is None or str(out) == "":
        raise ValueError(f"explore() needs an output directory (out=...), got {out!r}")
    return explore_config(config, Path(out), instance, progress, wait)


def explore_config(
    config: TrialConfig,
    out: Path,
    env: Environment | None = None,
    progress: bool | Callable[[int], None] = False,
    wait: bool = False,
) -> Trial:
    """`explore` of a TrialConfig into the trial directory `out`; env: an instance to use in
    place of `make_env(config.env, **config.env_options())` (its settings are the config's)."""
    env = make_env(config.env, **config.env_options()) if env is None else env
    check_writable(out)
    out.parent.mkdir(parents=True, exist_ok=True)

    explorer_seed, env_seed = np.random.SeedSequence(config.seed).spawn(2)
    explorer = Explorer(
        config.arch,
        env.layout,
        env.motor_dim,
        np.random.default_rng(explorer_seed),
        interest_form=config.interest_form,
        sigma_ratio=config.sigma_ratio,
        regression=config.regression,
    )
    env.reset_rng(env_seed)
    record = trial_record(config, env, explorer, out)
    store = TrialStore(out)
    with StopSignals() as stop:
        try:
            with contextlib.ExitStack() as held:
                store.check_is_trial()  # before the lock too: a refusal leaves no .lock file
                with stop.immediate():  # waiting for the lock: a signal stops at once
                    held.enter_context(trial_lock(out, wait=wait))
                trial = _explore_locked(
                    explorer, env, store, record, config.checkpoint_every, progress, stop
                )
            if stop.signum is not None:  # noted after the last commit: stop all the same
                raise TrialInterrupted(out, trial.iterations, stop.signum)
            return trial
        except Stopped as stopped:
            raise TrialInterrupted(out, store.committed(), stopped.signum) from None


def _explore_locked(
    explorer: Explorer,
    env: Environment,
    store: TrialStore,
    config: dict,
    checkpoint_every: int,
    progress: bool | Callable[[int], None],
    stop: StopSignals,
) -> Trial:
    """explore() once the trial's lock is held: check, clean, heal, replay, run."""
    out, iterations = store.path, config["iterations"]
    store.check_is_trial()
    healed = store.heal_records(config)
    if healed:
        print(f"macob: {healed}", file=sys.stderr)
    if store.exists():
        stored = store.config()
        conflicts = config_conflicts(stored, config)
        if conflicts:
            raise TrialConfigError(
                f"{out} holds a different trial (differs in: {', '.join(conflicts)}); "
                "choose another directory"
            )
        have = store.state().iterations
        if iterations < have:
            raise TrialConfigError(
                f"{out} holds {have} iterations, more than the {iterations} asked; ask for "
                f"--iterations {have} or more (load_trial reads it), or choose another directory"
            )
        had = upgrade_config(stored["env"])  # (an older record is rewritten only with news)
        moved = {**stored, "iterations": iterations, "env": had | config["env"]}
        if moved != {**stored, "env": had}:  # a longer trial, or its scene file found elsewhere
            store.write_config(moved)
    else:
        store.create(config)

    store.remove_strays()
    try:
        with stop.immediate():
            done = store.load()
    except DamagedTrialError as damage:
        state = store.heal(damage)
        print(
            f"macob: {damage.file} is damaged ({damage.reason}): dropped with the chunks after "
            f"it; recomputing from the last intact checkpoint, iteration "
            f"{state.iterations}",
            file=sys.stderr,
        )
        with stop.immediate():
            done = store.load()
    state = store.state()
    if state.iterations >= iterations:
        return trial_of(out, store.config(), done)
    with threadpool_limits(limits=1):
        if state.iterations:
            with stop.immediate():
                explorer.replay(done["motor"], done["sensory"], done["module"], done["goal"])
            assert state.rng is not None  # records.check_state: a resumable state has them
            explorer.rng.bit_generator.state = state.rng["explorer"]
            env.rng.bit_generator.state = state.rng["env"]
        run(explorer, env, store, state, iterations, checkpoint_every, progress, stop)
    del explorer  # its models are freed before the trial's arrays are loaded (peak memory)
    return load_trial(out)


def run(
    explorer: Explorer,
    env: Environment,
    store: TrialStore,
    state: TrialState,
    iterations: int,
    checkpoint_every: int,
    progress: bool | Callable[[int], None],
    stop: StopSignals,
) -> None:
    """The exploration loop, from state.iterations to `iterations`, with checkpoints; the
    interests recorded with a chunk are those `Explorer.settle` gives at its commit.

    progress: True (a progress bar), False, or a function called with the iteration count
    every 100 iterations and at the end (a sweep's worker reports to its sweep with it).

    A signal noted by `stop` ends it at the next whole iteration: the iterations done are
    committed with the RNG states after them, then TrialInterrupted is raised.
    """
    n_modules, dim = len(explorer.modules), env.sensory_dim
    start = state.iterations
    notify = progress if callable(progress) else None
    bar = tqdm(
        total=iterations,
        initial=start,
        disable=not progress or notify is not None,
        unit="it",
        desc=f"{explorer.arch.name} {store.path.name}",
        mininterval=0.5,
    )
    names = explorer.module_names

    def buffers(n: int) -> dict[str, np.ndarray]:
        return {
            "motor": np.empty((n, env.motor_dim)),
            "sensory": np.empty((n, dim)),
            "module": np.empty(n, dtype=np.int16),
            "goal": np.full((n, dim), np.nan),
            "interest": np.empty((n, n_modules)),
        }

    def rng_states() -> dict[str, Any]:
        return {"explorer": explorer.rng.bit_generator.state, "env": env.rng.bit_generator.state}

    def commit(chunk: dict[str, np.ndarray], count: int, rng: dict[str, Any]) -> None:
        nonlocal state
        chunk["interest"][:count] = explorer.settle(count)
        state = store.write_chunk({k: v[:count] for k, v in chunk.items()}, state, rng)

    t = start
    chunk, filled = buffers(min(checkpoint_every, iterations - t)), 0
    try:
        while t < iterations and stop.signum is None:
            at_start = rng_states()
            proposal = explorer.propose()
            sensory = env.execute(proposal.motor)
            explorer.observe(proposal, sensory)
            chunk["motor"][filled] = proposal.motor
            chunk["sensory"][filled] = sensory
            chunk["module"][filled] = proposal.module
            if proposal.goal is not None:
                chunk["goal"][filled, explorer.modules[proposal.module].dims] = proposal.goal
            filled += 1
            t += 1
            if filled == len(chunk["motor"]):
                commit(chunk, filled, rng_states())
                chunk, filled = buffers(min(checkpoint_every, iterations - t)), 0
            if notify is not None and t % 100 == 0:
                notify(t)
            elif progress and t % 100 == 0:
                bar.update(t - bar.n)
                if t % 1000 == 0:
                    interests = explorer.interests()
                    top = np.argsort(-interests)[:3]
                    bar.set_postfix_str(" ".join(f"{names[i]}={interests[i]:.2e}" for i in top))
        bar.update(t - bar.n)
        if notify is not None:
            notify(t)
        if stop.signum is not None:
            if filled:
                commit(chunk, filled, rng_states())
            raise TrialInterrupted(store.path, state.iterations, stop.signum)
    except KeyboardInterrupt as interrupt:
        if isinstance(interrupt, TrialInterrupted):
            raise
        # raised by code inside the iteration (not by a signal): keep the whole ones before it
        if filled:
            commit(chunk, filled, at_start)
        raise TrialInterrupted(store.path, state.iterations) from None
    finally:
        bar.close()
