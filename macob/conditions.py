"""Conditions files: a study is a list of conditions x trials, read from TOML, validated on load.

    [study]                       settings shared by every condition (defaults shown)
    name = "my-study"             required; names the study in the report
    description = ""
    env = "reference"             "reference" (exact kinematics), "mujoco" (physics), "mujoco-3d",
                                  "mujoco-contact" or "mujoco-3d-contact"
    scene = "my_scene.xml"        an MJCF scene (docs/scenes.md), relative to this file, or a
                                  shipped scene name; default: the environment's own scene
    imports = ["my_arch.py"]      modules registering architectures or models (a .py file
                                  relative to this file, or a module name), imported first
    dmp = "G"                     DMP basis variant: "A", "B" or "G"
    trials = 10                   trials per condition
    iterations = 100000           iterations per trial
    checkpoint_every = 2000       iterations between checkpoints of a trial
    interest_form = "code"        learning progress as the original code, or "paper" (Eq. 2)
    sigma_ratio = 0.01            exploration noise std / motor range
    regression = "gram"           the LWLR model's regression route, "gram" or "pinv" (the
                                  original's literal formula)
    seed = 0                      mixed into every trial's seed (change it for fresh seeds)

    [evaluation]                  competence evaluation
    goals = 1000                  the first N of the 1,000 shared goals
    models = ["NN", "LWLR"]       exploitation models
    checkpoints = [0.0, 0.25, 0.5, 0.75, 1.0]   fractions of a trial's iterations

    [grid]                        conditions = every architecture x every noise level
    architectures = ["RmB", "M-NN-AMB"]
    noise = [0.0, 0.1]            stick-angle noise std, units of pi

    [[condition]]                 and / or single conditions, each overriding any [study]
    arch = "M-NN-AMB"             trial setting (env, scene, dmp, trials, iterations, ...)
    noise = 0.1
    name = "amb-noisy"            optional; default "<arch>/noise-<noise>", a directory path

Every (condition, trial index) is one trial whose seed is derived from the study seed, the
condition name and the index (`trial_seed`), so a trial keeps its seed when conditions are
added, removed or reordered. Any unknown key, unknown architecture or bad value raises
`ConditionsError` naming the file, the key and the valid choices.
"""

from __future__ import annotations

import hashlib
import math
import re
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path, PurePosixPath

from macob.dmp import DEFAULT_VARIANT, VARIANTS
from macob.envs import BACKENDS
from macob.exploration.architectures import ARCHITECTURES, REGRESSIONS
from macob.exploration.plugins import PluginError, import_plugins
from macob.learning import MODELS
from macob.learning.interest import FORMS
from macob.limits import MAX_ITERATIONS, MAX_NOISE, MAX_SIGMA_RATIO, MAX_STUDY_TRIALS, MAX_TRIALS
from macob.scene import SceneError, load_scene

MAX_GOALS = 1000
TRIAL_DIR = "trial-{index:03d}"
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._+-]*(/[A-Za-z0-9][A-Za-z0-9._+-]*)*$")


class ConditionsError(ValueError):
    """A conditions file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Evaluation:
    """Competence evaluation settings."""

    goals: int = 1000
    models: tuple[str, ...] = MODELS
    checkpoints: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)


@dataclass(frozen=True)
class Condition:
    """One exploration condition: an architecture on an environment, run for `trials` trials.

    scene: an MJCF file's absolute path or a shipped scene's name (None: the environment's
    own); imports: the plugins (`macob.exploration.plugins`) its architecture needs.
    """

    name: str
    arch: str
    noise: float = 0.0
    env: str = "reference"
    dmp: str = DEFAULT_VARIANT
    trials: int = 10
    iterations: int = 100_000
    checkpoint_every: int = 2000
    interest_form: str = "code"
    sigma_ratio: float = 0.01
    regression: str = "gram"
    scene: str | None = None
    imports: tuple[str, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "imports", tuple(self.imports))  # sweep.json holds lists


@dataclass(frozen=True)
class TrialSpec:
    """One trial of a study: its condition, index, seed and directory (relative to the sweep)."""

    study: str
    condition: Condition
    index: int
    seed: int
    evaluation: Evaluation

    @property
    def path(self) -> PurePosixPath:
        return PurePosixPath(self.condition.name) / TRIAL_DIR.format(index=self.index)

    @property
    def label(self) -> str:
        return str(self.path)


@dataclass(frozen=True)
class Study:
    """A validated conditions file."""

    name: str
    conditions: tuple[Condition, ...]
    evaluation: Evaluation = field(default_factory=Evaluation)
    description: str = ""
    seed: int = 0
    source: Path | None = None

    def trials(self) -> list[TrialSpec]:
        """Every (condition, index) of the study, in file order."""
        return [TrialSpec(self.name, c, i, trial_seed(self.seed, c.name, i), self.evaluation)
                for c in self.conditions for i in range(c.trials)]

    def condition(self, name: str) -> Condition:
        for condition in self.conditions:
            if condition.name == name:
                return condition
        raise KeyError(f"no condition {name!r} in study {self.name!r}")


def trial_seed(study_seed: int, condition: str, index: int) -> int:
    """A stable 63-bit seed from (study seed, condition name, trial index): SHA-256, not hash()."""
    digest = hashlib.sha256(f"macob:{study_seed}:{condition}:{index}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def default_name(arch: str, noise: float) -> str:
    return f"{arch}/noise-{noise:g}"


def _positive_int(v):
    return v >= 1


def _in(low, high):
    """A check that a number is in [low, high] (NaN is not; no float conversion of an int)."""
    return lambda v: low <= v <= high


def _non_negative(v):
    return math.isfinite(v) and v >= 0


_ITERATIONS = f"an integer in 1..{MAX_ITERATIONS:,}"
_NOISE = _in(0.0, MAX_NOISE), f"a number in [0, {MAX_NOISE:g}] (stick-angle std, units of pi)"
# Trial settings: key -> ("str", the valid choices) or (kind, check, what is expected). [study]
# sets them for all conditions, a [[condition]] may override them.
TRIAL_SETTINGS = {
    "env": ("str", tuple(BACKENDS)),
    "dmp": ("str", VARIANTS),
    "trials": ("int", _in(1, MAX_TRIALS), f"an integer in 1..{MAX_TRIALS:,}"),
    "iterations": ("int", _in(1, MAX_ITERATIONS), _ITERATIONS),
    "checkpoint_every": ("int", _in(1, MAX_ITERATIONS), _ITERATIONS),
    "interest_form": ("str", tuple(FORMS)),
    "sigma_ratio": ("float", _in(0.0, MAX_SIGMA_RATIO), f"a number in [0, {MAX_SIGMA_RATIO:g}]"),
    "regression": ("str", REGRESSIONS),
    "scene": ("scene", None),
}
STUDY_KEYS = ("name", "description", "seed", *TRIAL_SETTINGS, "imports")
EVALUATION_KEYS = ("goals", "models", "checkpoints")
GRID_KEYS = ("architectures", "noise")
CONDITION_KEYS = ("arch", "noise", "name", *TRIAL_SETTINGS)
TOP_KEYS = ("study", "evaluation", "grid", "condition")


class _Checker:
    """Validation helpers that name the file and the key in every error."""

    def __init__(self, source: str, base: Path):
        self.source = source
        self.base = base

    def fail(self, where: str, message: str):
        raise ConditionsError(f"{self.source}: {where}: {message}")

    def keys(self, table, allowed, where: str):
        if not isinstance(table, dict):
            self.fail(where, f"must be a table, got {_show(table)}")
        for key in table:
            if key not in allowed:
                self.fail(f"{where} {key}", f"unknown key {key!r}; valid keys: "
                          f"{', '.join(allowed)}")

    def integer(self, value, where: str, check=_positive_int, expected="an integer >= 1") -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not check(value):
            self.fail(where, f"must be {expected}, got {_show(value)}")
        return value

    def number(self, value, where: str, check=_non_negative, expected="a number >= 0") -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not check(value):
            self.fail(where, f"must be {expected}, got {_show(value)}")
        return float(value)

    def string(self, value, where: str) -> str:
        if not isinstance(value, str):
            self.fail(where, f"must be a string, got {_show(value)}")
        return value

    def choice(self, value, where: str, choices) -> str:
        if not isinstance(value, str) or value not in choices:
            self.fail(where, f"unknown value {_show(value)}; valid choices: {', '.join(choices)}")
        return value

    def array(self, value, where: str) -> list:
        if not isinstance(value, list) or not value:
            self.fail(where, f"must be a non-empty array, got {_show(value)}")
        return value

    def setting(self, key: str, value, where: str):
        kind, check, *expected = TRIAL_SETTINGS[key]
        if kind == "scene":
            return self.scene(value, where)
        if kind == "str":
            return self.choice(value, where, check)
        if kind == "int":
            return self.integer(value, where, check, *expected)
        return self.number(value, where, check, *expected)


    def scene(self, value, where: str) -> str:
        """A shipped scene's name, or an .xml file relative to `base` (its absolute path)."""
        value = self.string(value, where)
        if not value.endswith(".xml"):
            try:
                load_scene(value)
            except SceneError as error:
                self.fail(where, str(error))
            return value
        path = (self.base / value).resolve()
        if not path.is_file():
            self.fail(where, f"scene file not found: {path} (a path relative to the "
                      "conditions file, or a shipped scene name)")
        return str(path)

    def imports(self, value, where: str) -> tuple[str, ...]:
        """Plugin modules, .py files made absolute (relative to `base`), imported here."""
        specs = [self.string(v, where) for v in self.array(value, where)]
        specs = tuple(str((self.base / v).resolve()) if v.endswith(".py") else v for v in specs)
        try:
            import_plugins(specs)
        except PluginError as error:
            self.fail(where, str(error))
        return specs


def _show(value) -> str:
    return repr(value) if not isinstance(value, dict) else "a table"


def parse_study(data: dict, source: str = "<conditions>", base: Path | None = None) -> Study:
    """Validate a parsed conditions file (a dict as tomllib returns it) into a Study; relative
    scene and plugin paths are relative to `base` (default: the working directory)."""
    c = _Checker(source, Path.cwd() if base is None else Path(base))
    c.keys(data, TOP_KEYS, "top level")
    if "study" not in data:
        c.fail("[study]", "missing table; it needs at least name = \"...\"")
    study = data["study"]
    c.keys(study, STUDY_KEYS, "[study]")
    if "name" not in study:
        c.fail("[study] name", "missing; give the study a name")
    name = c.string(study["name"], "[study] name")
    if not _NAME.match(name) or "/" in name:
        c.fail("[study] name", f"must be letters, digits, '.', '_', '+' or '-', got {name!r}")
    description = c.string(study.get("description", ""), "[study] description")
    seed = c.integer(study.get("seed", 0), "[study] seed", lambda v: v >= 0, "an integer >= 0")
    imports = c.imports(study["imports"], "[study] imports") if "imports" in study else ()
    defaults = {key: c.setting(key, study[key], f"[study] {key}")
                for key in TRIAL_SETTINGS if key in study}

    evaluation = _evaluation(c, data.get("evaluation", {}))

    specs = []  # (arch, noise, name, overrides, where)
    if "grid" in data:
        grid = data["grid"]
        c.keys(grid, GRID_KEYS, "[grid]")
        for key in GRID_KEYS:
            if key not in grid:
                c.fail(f"[grid] {key}", "missing")
        archs = c.array(grid["architectures"], "[grid] architectures")
        noises = c.array(grid["noise"], "[grid] noise")
        for arch in archs:
            c.choice(arch, "[grid] architectures", ARCHITECTURES)
        noises = [c.number(v, "[grid] noise", *_NOISE) for v in noises]
        for arch in archs:
            for noise in noises:
                specs.append((arch, noise, None, {}, "[grid]"))
    conditions = data.get("condition", [])
    if not isinstance(conditions, list):
        c.fail("[[condition]]", "must be an array of tables ([[condition]])")
    for i, table in enumerate(conditions):
        where = f"[[condition]] #{i + 1}"
        c.keys(table, CONDITION_KEYS, where)
        if "arch" not in table:
            c.fail(f"{where} arch", f"missing; valid architectures: "
                   f"{', '.join(ARCHITECTURES)}")
        arch = c.choice(table["arch"], f"{where} arch", ARCHITECTURES)
        noise = c.number(table.get("noise", 0.0), f"{where} noise", *_NOISE)
        cname = table.get("name")
        if cname is not None:
            cname = c.string(cname, f"{where} name")
            if not _NAME.match(cname) or ".." in cname.split("/"):
                c.fail(f"{where} name", "must be a relative path of letters, digits, '.', "
                       f"'_', '+' or '-' parts separated by '/', got {cname!r}")
        overrides = {key: c.setting(key, table[key], f"{where} {key}")
                     for key in TRIAL_SETTINGS if key in table}
        specs.append((arch, noise, cname, overrides, where))
    if not specs:
        c.fail("conditions", "none given; add a [grid] table or [[condition]] tables")

    built, seen = [], {}
    for arch, noise, cname, overrides, where in specs:
        cname = cname or default_name(arch, noise)
        if cname in seen:
            c.fail(f"{where} name", f"duplicate condition {cname!r} (also in {seen[cname]}); "
                   "give each condition a distinct name = \"...\"")
        seen[cname] = where
        condition = Condition(name=cname, arch=arch, noise=noise, imports=imports,
                              **{**defaults, **overrides})
        _check_scene_dim(c, condition, where)
        built.append(condition)
    total = sum(condition.trials for condition in built)
    if total > MAX_STUDY_TRIALS:
        c.fail("conditions", f"{total:,} trials in all; a study holds at most "
               f"{MAX_STUDY_TRIALS:,} (split it into several)")
    return Study(name=name, conditions=tuple(built), evaluation=evaluation,
                 description=description, seed=seed)


def _check_scene_dim(c: _Checker, condition: Condition, where: str):
    """A condition's scene must be one its environment simulates (planar or spatial)."""
    if condition.scene is None:
        return
    dims = BACKENDS[condition.env].space_dims
    dim = load_scene(condition.scene).dim
    if dim not in dims:
        c.fail(f"{where} scene", f"{condition.scene} is a {dim}-D scene; env "
               f"{condition.env!r} simulates {' or '.join(f'{d}-D' for d in dims)} scenes")


def _evaluation(c: _Checker, table) -> Evaluation:
    c.keys(table, EVALUATION_KEYS, "[evaluation]")
    goals = c.integer(table.get("goals", MAX_GOALS), "[evaluation] goals",
                      lambda v: 1 <= v <= MAX_GOALS, f"an integer in 1..{MAX_GOALS}")
    models = tuple(c.array(table.get("models", list(MODELS)), "[evaluation] models"))
    for model in models:
        c.choice(model, "[evaluation] models", MODELS)
    if len(set(models)) != len(models):
        c.fail("[evaluation] models", f"duplicate model in {list(models)}")
    fractions = c.array(table.get("checkpoints", [0.0, 0.25, 0.5, 0.75, 1.0]),
                        "[evaluation] checkpoints")
    fractions = tuple(c.number(v, "[evaluation] checkpoints", lambda v: 0 <= v <= 1,
                               "fractions in [0, 1]") for v in fractions)
    if list(fractions) != sorted(set(fractions)):
        c.fail("[evaluation] checkpoints", f"must be increasing, got {list(fractions)}")
    return Evaluation(goals=goals, models=models, checkpoints=fractions)


def load_study(path: str | Path) -> Study:
    """Read and validate a conditions file (TOML)."""
    path = Path(path)
    if path.is_dir():
        raise ConditionsError(f"{path} is a directory, not a conditions file (TOML)")
    if not path.is_file():
        raise ConditionsError(f"conditions file not found: {path}")
    try:  # utf-8-sig: a byte-order mark, as some Windows editors write, is not TOML's concern
        data = tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except UnicodeDecodeError as error:
        raise ConditionsError(f"{path}: not a TOML text file (byte {error.start} is not "
                              "UTF-8)") from None
    except tomllib.TOMLDecodeError as error:
        raise ConditionsError(f"{path}: invalid TOML: {error}") from None
    study = parse_study(data, str(path), base=path.parent)
    return replace(study, source=path)
