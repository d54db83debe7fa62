"""A trial's configuration: one frozen `TrialConfig` (a study condition plus the seed), its
defaults here and nowhere else, validated on construction, read from and written to config.json.

    TrialConfig(arch="M-NN-AMB", env="mujoco", noise=0.1, seed=3)      the defaults for the rest
    config.to_json()          the keys config.json holds for it (the trial adds what the
                              environment and the explorer record: physics, modules, dims, ...)
    TrialConfig.from_json(d)  back from a config.json (files older than a key mean its
                              `ADDED_KEYS` value: no "regression" is "gram")
    a.conflicts(b)            "key a-value (wanted b-value)" for every setting that changes
                              results (not iterations: a longer trial continues a shorter one;
                              not checkpoint_every)

A scene is None (the environment's own), a shipped scene's name, or an MJCF file, known by its
SHA-256 (a file moved with its study is still the same scene). Adding a knob is one field here
(with its check in `__post_init__`) and its use.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from macob import defaults
from macob.dmp import DEFAULT_VARIANT, check_variant
from macob.envs import BACKENDS
from macob.exploration.architectures import architecture
from macob.learning.interest import FORMS
from macob.limits import MAX_ITERATIONS, MAX_NOISE, MAX_SIGMA_RATIO, check_float, check_int
from macob.scene import scene_sha256

REGRESSIONS = ("gram", "pinv")  # LWLR's least squares: normal equations, or a pseudo-inverse
# config.json keys added after trials were written without them: what such a file means
ADDED_KEYS: dict[str, Any] = {"regression": "gram"}
# Settings that do not change a trial's results: the first N iterations do not depend on the
# trial's length (a longer run continues a stored trial), nor on where the checkpoints fall.
NEUTRAL = ("iterations", "checkpoint_every")
ENV_KEYS = ("env", "noise", "dmp", "scene")  # the settings config.json keeps under "env"


def _choice(value: object, name: str, choices: tuple[str, ...], valid: str = "valid") -> str:
    """value if it is one of `choices`, else a ValueError naming it and them."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"unknown {name} {value!r}; {valid}: {', '.join(choices)}")
    return value


@dataclass(frozen=True)
class TrialConfig:
    """One trial: an architecture on an environment for `iterations` iterations from `seed`.

    arch: a registered architecture (any letter case; stored by its own name)
    env: a backend name (macob.envs.BACKENDS); noise: stick-angle std, units of pi;
    dmp: DMP basis variant; scene: None, a shipped scene name or an MJCF file (made absolute)
    checkpoint_every: iterations between commits; interest_form: "code" or "paper" (Eq. 2);
    sigma_ratio: exploration noise std / motor range; regression: the LWLR models' least
    squares, "gram" or "pinv" (no effect on architectures without an LWLR model)
    scene_sha256: a scene file's hash, computed from the file (given by `from_json`)
    """

    arch: str
    env: str = "reference"
    noise: float = 0.0
    dmp: str = DEFAULT_VARIANT
    scene: str | None = None
    iterations: int = 100_000
    seed: int = 0
    checkpoint_every: int = defaults.CHECKPOINT_EVERY
    interest_form: str = defaults.INTEREST_FORM
    sigma_ratio: float = defaults.SIGMA_RATIO
    regression: str = defaults.REGRESSION
    scene_sha256: str | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        checked = {
            "arch": architecture(self.arch).name,
            "env": _choice(self.env, "environment", tuple(BACKENDS), "valid environments"),
            "noise": check_float(
                self.noise, "noise", 0.0, MAX_NOISE, "stick-angle std, units of pi"
            ),
            "dmp": check_variant(self.dmp),
            "iterations": check_int(self.iterations, "iterations", 1, MAX_ITERATIONS),
            "seed": check_int(self.seed, "seed", 0),
            "checkpoint_every": check_int(
                self.checkpoint_every, "checkpoint_every", 1, MAX_ITERATIONS
            ),
            "interest_form": _choice(self.interest_form, "interest form", FORMS),
            "sigma_ratio": check_float(
                self.sigma_ratio,
                "sigma_ratio",
                0.0,
                MAX_SIGMA_RATIO,
                "exploration noise std / motor range",
            ),
            "regression": _choice(self.regression, "regression route", REGRESSIONS),
        }
        if self.scene is not None:
            if not isinstance(self.scene, str) or not self.scene:
                raise ValueError(f"scene must be a scene name or an MJCF file, got {self.scene!r}")
            if self.scene.endswith(".xml") and self.scene_sha256 is None:
                path = Path(self.scene)
                if not path.is_file():
                    raise ValueError(f"scene file not found: {self.scene}")
                checked |= {"scene": str(path.resolve()), "scene_sha256": scene_sha256(path)}
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def replace(self, **changes: Any) -> TrialConfig:
        """This configuration with `changes` (checked again)."""
        return dataclasses.replace(self, **changes)

    def to_json(self) -> dict[str, Any]:
        """The keys of config.json this configuration sets: the environment's settings under
        "env" (a scene of None left to the environment's record), the others at the top."""
        env = {name: getattr(self, name) for name in ENV_KEYS if getattr(self, name) is not None}
        if self.scene_sha256 is not None:
            env["scene_sha256"] = self.scene_sha256
        return {name: getattr(self, name) for name in _top_keys()} | {"env": env}

    @classmethod
    def from_json(cls, data: dict[str, Any], trial_dir: str | Path | None = None) -> TrialConfig:
        """The configuration of a config.json (`data`, as `records.check_config` accepts it);
        a scene file recorded relative to the trial (`scene_record`) is made absolute when
        `trial_dir` is given. Keys a file lacks take their defaults (`ADDED_KEYS`); the other
        keys (versions, modules, physics, ...) are the environment's and the explorer's."""
        env = data["env"]
        settings = {name: data[name] for name in _top_keys() if name in data}
        settings |= {name: env[name] for name in ENV_KEYS if name in env}
        if "scene_sha256" in env:
            settings["scene_sha256"] = env["scene_sha256"]
            if trial_dir is not None:
                settings["scene"] = str((Path(trial_dir) / env["scene"]).resolve())
        return cls(**settings)

    def conflicts(self, wanted: TrialConfig) -> list[str]:
        """How this (stored) configuration differs from `wanted` in what changes results: one
        "name stored-value (wanted wanted-value)" per setting, in field order. A scene of None
        (the environment's own) differs from none; scene files compare by their SHA-256."""
        files = self.scene_sha256 is not None and wanted.scene_sha256 is not None
        diff = []
        for name in (f.name for f in dataclasses.fields(self)):
            have, want = getattr(self, name), getattr(wanted, name)
            if name == "scene" and (files or have is None or want is None):
                continue  # files by their hashes (below); None: whatever the environment's
            if name == "scene_sha256" and not files:
                continue
            if name not in NEUTRAL and have != want:
                diff.append(f"{name} {have!r} (wanted {want!r})")
        return diff

    def env_options(self) -> dict[str, Any]:
        """The keyword arguments of `make_env(self.env, ...)`: noise, dmp and the scene."""
        scene = {} if self.scene is None else {"scene": self.scene}
        return {"noise": self.noise, "dmp": self.dmp, **scene}


def _top_keys() -> tuple[str, ...]:
    """TrialConfig's settings config.json holds at its top level (not under "env")."""
    return tuple(
        f.name for f in dataclasses.fields(TrialConfig) if f.name not in (*ENV_KEYS, "scene_sha256")
    )


def with_added_keys(record: dict[str, Any]) -> dict[str, Any]:
    """A config.json record with the `ADDED_KEYS` it lacks, set to what their absence means."""
    return {**ADDED_KEYS, **record}


def default(name: str) -> Any:
    """The default of TrialConfig's setting `name` (for the CLI's options)."""
    return TrialConfig.__dataclass_fields__[name].default
