"""The report of a sweep: the paper's Tables I and II with statistics, figures and a video.

`write_report(dir)` reads a sweep directory (`macob.sweep`) and writes, next to each other:

    report.md                 the tables (with the paper's values), the tests, the figures
    table1.csv                cells reached: min, Q1, median, Q3, max per condition, + paper
    table2.csv                median competence error per condition and model, + paper
    mannwhitney.csv           the comparisons the paper reports, one row per pair of conditions
    trials.csv                per trial: seed, cells per space, median error per model
    exploration_curves.csv    cells vs iterations per condition: median, Q1, Q3
    competence_curves.csv     median error vs iterations per condition and model
    fig3_end_positions.png    end positions of magnetic1 and hookloop1 over one trial per arch
    fig4_interests.png        interest of every module vs iterations in an AMB trial
    exploration.png           cells vs iterations per architecture, quartile bands
    competence.png            median competence error vs iterations
    tool_use.mp4              a movement that moved magnetic1, rendered

Numbers follow spec 5.1 / 5.2: cells are counted on the [-2, 2]^d grid with 10 bins, pooled
over the two spaces and the trials, printed truncated (int()); Table II pools the errors of both
spaces and all goals of all trials at the last checkpoint. Only trials that are finished and
evaluated count; the report says how many that is.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from macob.atomic import read_json, write_json, write_text
from macob.conditions import Condition, Study, TrialSpec
from macob.evaluate import paper
from macob.evaluate.competence import SUMMARY_FILE, load_competence
from macob.evaluate.exploration import TABLE_SPACES, exploration_curve
from macob.evaluate.stats import format_p, mann_whitney, table_i_numbers

EXPLORATION_FILE = "exploration.json"
CURVE_POINTS = 101
VIDEO = "tool_use.mp4"


# ---------------------------------------------------------------------------------------------
# Per-trial summaries

def read_arrays(path: Path, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Some of a trial's committed arrays (e.g. only "sensory"), verified and concatenated over
    its chunks (DamagedTrialError names a damaged chunk)."""
    from macob.explore.store import TrialStore

    arrays = TrialStore(path).load(keys)
    return arrays or {key: np.empty((0,)) for key in keys}


def curve_points(iterations: int) -> np.ndarray:
    """Iteration counts (1-based) at which exploration curves are kept: CURVE_POINTS, even."""
    return np.unique(np.linspace(1, iterations, CURVE_POINTS).round().astype(int))


def exploration_summary(path: str | Path) -> dict:
    """Cells reached in the Table I spaces, final and along the trial; cached in the trial dir.

    Returns {"iterations": n, "cells": {space: int}, "x": [...], "curves": {space: [...]}}.
    """
    from macob.explore.store import TrialStore
    from macob.layout import layout_of
    from macob.scene import load_scene

    path = Path(path)
    n = TrialStore(path).state()["iterations"]
    cache = path / EXPLORATION_FILE
    if cache.is_file():
        cached = read_json(cache)
        if cached.get("iterations") == n and cached.get("spaces") == list(TABLE_SPACES):
            return cached
    config = read_json(path / "config.json")
    layout = layout_of(load_scene(config["env"]["scene"]))
    sensory = read_arrays(path, ("sensory",))["sensory"]
    x = curve_points(n) if n else np.array([], dtype=int)
    curves = {s: exploration_curve(layout.project(sensory, s)) for s in TABLE_SPACES}
    summary = {"iterations": n, "spaces": list(TABLE_SPACES),
               "cells": {s: int(c[-1]) if len(c) else 0 for s, c in curves.items()},
               "x": x.tolist(), "curves": {s: c[x - 1].tolist() for s, c in curves.items()}}
    write_json(cache, summary)
    return summary


@dataclass
class TrialResult:
    """What the report uses of one trial."""

    spec: TrialSpec
    path: Path
    iterations: int
    cells: dict[str, int]
    curve_x: np.ndarray
    curves: dict[str, np.ndarray]
    checkpoints: np.ndarray
    errors: np.ndarray  # (C, M, S, G)
    models: tuple[str, ...]
    explore_seconds: float | None
    evaluate_seconds: float | None
    versions: dict = field(default_factory=dict)

    def final_errors(self, model: str) -> np.ndarray:
        return self.errors[-1, self.models.index(model)].ravel()


@dataclass
class ConditionResult:
    condition: Condition
    planned: int
    trials: list[TrialResult] = field(default_factory=list)
    unfinished: list[str] = field(default_factory=list)

    def pooled_cells(self) -> np.ndarray:
        """Cells of every trial and space, (trials * spaces,)."""
        return np.array([t.cells[s] for t in self.trials for s in TABLE_SPACES])

    def pooled_errors(self, model: str) -> np.ndarray:
        return np.concatenate([t.final_errors(model) for t in self.trials])


def _seconds(path: Path) -> tuple[float | None, float | None]:
    """Explore and evaluate time of a trial run in one go (None when resumed or unknown)."""
    record = path / "sweep.json"
    if not record.is_file():
        return None, None
    runs = read_json(record).get("runs", [])
    explore = [r["explore_seconds"] for r in runs if r["from_iteration"] == 0
               and r["explore_seconds"]]
    evaluate = [r["evaluate_seconds"] for r in runs if r["evaluate_seconds"]]
    return (explore[-1] if explore else None), (evaluate[-1] if evaluate else None)


def collect(out: str | Path) -> tuple[Study, list[ConditionResult]]:
    """The sweep's study and, per condition, its finished and evaluated trials."""
    from macob.evaluate.competence import evaluation_settings
    from macob.explore.store import TrialStore
    from macob.sweep import read_sweep

    out = Path(out)
    study, specs = read_sweep(out)
    results = {c.name: ConditionResult(c, c.trials) for c in study.conditions}
    e = study.evaluation
    for spec in specs:
        path = out / spec.path
        result = results[spec.condition.name]
        config_file, state_file = path / "config.json", path / "state.json"
        if not (config_file.is_file() and state_file.is_file()):
            result.unfinished.append(spec.label)
            continue
        config = read_json(config_file)
        summary_file = path / SUMMARY_FILE
        wanted = evaluation_settings(config, e.goals, e.models, e.checkpoints)
        if (read_json(state_file)["iterations"] < config["iterations"]
                or not summary_file.is_file()
                or read_json(summary_file).get("settings") != wanted):
            result.unfinished.append(spec.label)
            continue
        TrialStore(path).verify()  # a damaged chunk: DamagedTrialError, one line naming it
        explored = exploration_summary(path)
        competence = load_competence(path)
        explore_s, evaluate_s = _seconds(path)
        result.trials.append(TrialResult(
            spec=spec, path=path, iterations=explored["iterations"], cells=explored["cells"],
            curve_x=np.array(explored["x"]),
            curves={s: np.array(v) for s, v in explored["curves"].items()},
            checkpoints=competence.iterations, errors=competence.errors.astype(np.float32),
            models=competence.models, explore_seconds=explore_s, evaluate_seconds=evaluate_s,
            versions=config.get("versions", {})))
    return study, list(results.values())


# ---------------------------------------------------------------------------------------------
# Tables

def noise_label(noise: float) -> str:
    return {False: "No", True: "Yes"}.get(paper.paper_noise(noise), f"{noise:g}")


def table_i_rows(conditions: list[ConditionResult]) -> list[dict]:
    rows = []
    for result in conditions:
        c = result.condition
        row = {"condition": c.name, "architecture": c.arch, "noise": c.noise,
               "trials": len(result.trials)}
        values = result.pooled_cells()
        ours = table_i_numbers(values) if values.size else (None,) * 5
        published = paper.table_i(c.arch, c.noise) or (None,) * 5
        for key, v, p in zip(("min", "q1", "median", "q3", "max"), ours, published,
                             strict=True):
            row[key], row[f"paper_{key}"] = v, p
        rows.append(row)
    return rows


def table_ii_rows(conditions: list[ConditionResult], models) -> list[dict]:
    rows = []
    for result in conditions:
        c = result.condition
        row = {"condition": c.name, "architecture": c.arch, "noise": c.noise,
               "trials": len(result.trials)}
        for model in models:
            row[model] = (float(np.median(result.pooled_errors(model)))
                          if result.trials else None)
            row[f"paper_{model}"] = paper.table_ii(c.arch, c.noise, model)
        rows.append(row)
    return rows


def _setting(c: Condition) -> tuple:
    """What must be equal for two conditions to be compared (all but arch and noise)."""
    return (c.env, c.dmp, c.iterations, c.interest_form, c.sigma_ratio)


def claim_rows(conditions: list[ConditionResult], models) -> list[dict]:
    """One row per (claim, pair of conditions, model) the study can test."""
    groups: dict[tuple, dict[tuple[str, bool], ConditionResult]] = {}
    for result in conditions:
        noisy = paper.paper_noise(result.condition.noise)
        if noisy is not None and result.trials:
            groups.setdefault(_setting(result.condition), {})[
                (result.condition.arch, noisy)] = result
    rows = []
    for setting, found in groups.items():
        for claim in paper.CLAIMS:
            for model in claim.models or (None,):
                if model is not None and model not in models:
                    continue
                for lower, higher in claim.pairs:
                    a, b = found.get((lower, claim.noise)), found.get((higher, claim.noise))
                    if a is None or b is None:
                        continue
                    if model is None:
                        x, y = a.pooled_cells(), b.pooled_cells()
                    else:
                        x, y = a.pooled_errors(model), b.pooled_errors(model)
                    test = mann_whitney(x, y)
                    rows.append({"table": claim.table, "claim": claim.text,
                                 "noise": noise_label(a.condition.noise),
                                 "model": model or "", "lower": a.condition.name,
                                 "higher": b.condition.name, "n_lower": test.n_lower,
                                 "n_higher": test.n_higher, "U": test.statistic, "p": test.p,
                                 "paper_p_below": claim.p_below,
                                 "agrees": bool(test.p < claim.p_below),
                                 "setting": "/".join(str(v) for v in setting)})
    return rows


def to_csv(rows: list[dict]) -> str:
    if not rows:
        return ""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)
    return buffer.getvalue()


def _fmt(value, digits: int = 3) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def _md_table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# Figures

def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _pick(conditions: list[ConditionResult], archs, prefer_noise: float = 0.0):
    """The first trial of the first condition with one of `archs`, noise-free first."""
    for arch in archs:
        candidates = [r for r in conditions if r.condition.arch == arch and r.trials]
        candidates.sort(key=lambda r: (r.condition.noise != prefer_noise,))
        if candidates:
            return candidates[0], candidates[0].trials[0]
    return None, None


def figure_end_positions(conditions, path: Path) -> str | None:
    """Fig. 3: final positions of magnetic1 and hookloop1 at every iteration of one trial."""
    from macob.layout import layout_of
    from macob.scene import load_scene

    archs = list(dict.fromkeys(r.condition.arch for r in conditions if r.trials))
    if not archs:
        return None
    plt = _plt()
    cols = min(4, len(archs))
    rows = -(-len(archs) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.2 * rows), squeeze=False)
    colours = {"magnetic1": "tab:blue", "hookloop1": "tab:red"}
    for ax in axes.ravel()[len(archs):]:
        ax.axis("off")
    for ax, arch in zip(axes.ravel(), archs, strict=False):
        result, trial = _pick(conditions, [arch])
        config = read_json(trial.path / "config.json")
        layout = layout_of(load_scene(config["env"]["scene"]))
        sensory = read_arrays(trial.path, ("sensory",))["sensory"]
        for space in TABLE_SPACES:
            xy = sensory[:, layout.final_position(space)]
            ax.scatter(xy[:, 0], xy[:, 1], s=4, alpha=0.4, color=colours[space], lw=0,
                       label=space)
        ax.set(xlim=(-1.55, 1.55), ylim=(-1.55, 1.55), aspect="equal",
               title=f"{arch}\n{result.condition.name} #{trial.spec.index}")
        ax.tick_params(labelsize=7)
        ax.title.set_fontsize(8)
    axes.ravel()[0].legend(fontsize=7, markerscale=4, loc="lower left")
    fig.suptitle("Fig. 3: end positions of the two objects over a trial", fontsize=10)
    return _save(plt, fig, path)


def figure_interests(conditions, path: Path) -> str | None:
    """Fig. 4: interest of every module along the iterations of an AMB trial."""
    result, trial = _pick(conditions, ["M-NN-AMB", "M-LWLR-AMB"])
    if trial is None:
        return None
    interests = read_arrays(trial.path, ("interest",))["interest"]
    names = read_json(trial.path / "config.json")["modules"]
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4))
    step = max(1, len(interests) // 2000)
    x = np.arange(1, len(interests) + 1)[::step]
    colours = plt.get_cmap("tab20").colors
    for i, name in enumerate(names):
        y = interests[::step, i]
        if interests[:, i].max() > 0:
            ax.plot(x, y, lw=1.2, label=name, color=colours[i % len(colours)])
        else:
            ax.plot(x, y, lw=0.6, color="0.7")
    ax.set(xlabel="iterations", ylabel="interest",
           title=f"Fig. 4: interest of the modules, {result.condition.name} "
                 f"trial {trial.spec.index} (grey: always 0)")
    ax.title.set_fontsize(9)
    ax.legend(fontsize=7, ncol=2)
    return _save(plt, fig, path)


def exploration_curve_rows(conditions) -> list[dict]:
    rows = []
    for result in conditions:
        if not result.trials:
            continue
        x = result.trials[0].curve_x
        curves = np.array([t.curves[s] for t in result.trials for s in TABLE_SPACES])
        q1, median, q3 = np.percentile(curves, [25, 50, 75], axis=0)
        rows += [{"condition": result.condition.name, "iterations": int(i), "q1": a,
                  "median": b, "q3": c} for i, a, b, c in zip(x, q1, median, q3, strict=True)]
    return rows


def _by_noise(conditions):
    noises = sorted({r.condition.noise for r in conditions if r.trials})
    return noises, {n: [r for r in conditions if r.condition.noise == n and r.trials]
                    for n in noises}


def figure_exploration(conditions, path: Path) -> str | None:
    noises, by_noise = _by_noise(conditions)
    if not noises:
        return None
    plt = _plt()
    fig, axes = plt.subplots(1, len(noises), figsize=(5.5 * len(noises), 4), squeeze=False)
    for ax, noise in zip(axes[0], noises, strict=True):
        for result in by_noise[noise]:
            x = result.trials[0].curve_x
            curves = np.array([t.curves[s] for t in result.trials for s in TABLE_SPACES])
            q1, median, q3 = np.percentile(curves, [25, 50, 75], axis=0)
            _band(ax, x, median, q1, q3, result.condition.arch, alpha=0.2, lw=1.5)
        ax.set(xlabel="iterations", ylabel="cells reached (magnetic1, hookloop1)",
               title=f"exploration, noise {noise_label(noise)}")
        ax.legend(fontsize=7)
    return _save(plt, fig, path)


def _save(plt, fig, path: Path) -> str:
    """Write a figure as PNG, free it, and return its file name (for the report's links)."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name


def _band(ax, x, median, q1, q3, label: str, alpha: float, **line_style):
    """A median line with its Q1-Q3 band in the line's colour."""
    (line,) = ax.plot(x, median, label=label, **line_style)
    ax.fill_between(x, q1, q3, color=line.get_color(), alpha=alpha, lw=0)


def competence_curve_rows(conditions, models) -> list[dict]:
    rows = []
    for result in conditions:
        if not result.trials:
            continue
        for model in models:
            errors = np.stack([t.errors[:, t.models.index(model)] for t in result.trials])
            per_trial = np.median(errors.reshape(len(errors), errors.shape[1], -1), axis=2)
            pooled = np.median(errors.transpose(1, 0, 2, 3).reshape(errors.shape[1], -1), axis=1)
            q1, q3 = np.percentile(per_trial, [25, 75], axis=0)
            for ci, size in enumerate(result.trials[0].checkpoints):
                rows.append({"condition": result.condition.name, "model": model,
                             "iterations": int(size), "median": float(pooled[ci]),
                             "trial_median_q1": float(q1[ci]),
                             "trial_median_q3": float(q3[ci])})
    return rows


def figure_competence(curve_rows, conditions, models, path: Path) -> str | None:
    noises, by_noise = _by_noise(conditions)
    if not noises or not curve_rows:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(models), len(noises),
                             figsize=(5.5 * len(noises), 3.8 * len(models)), squeeze=False)
    for i, model in enumerate(models):
        for j, noise in enumerate(noises):
            ax = axes[i, j]
            for result in by_noise[noise]:
                rows = [r for r in curve_rows if r["condition"] == result.condition.name
                        and r["model"] == model]
                _band(ax, [r["iterations"] for r in rows], [r["median"] for r in rows],
                      [r["trial_median_q1"] for r in rows], [r["trial_median_q3"] for r in rows],
                      result.condition.arch, alpha=0.15, marker="o", ms=3)
            ax.set(xlabel="iterations", ylabel="median competence error",
                   title=f"{model} exploitation, noise {noise_label(noise)}")
            ax.legend(fontsize=7)
    return _save(plt, fig, path)


# ---------------------------------------------------------------------------------------------
# Video

def render_tool_use(conditions, path: Path, candidates: int = 20) -> str:
    """Render a movement that moved magnetic1 to an mp4; returns one line for the report.

    The movement comes from the trial that moved magnetic1 most (noise-free conditions first),
    re-executed in its environment without noise to check that it still moves the object.
    """
    from macob.envs import make_env

    results = [(t.cells["magnetic1"], r, t) for r in conditions for t in r.trials]
    results = [x for x in results if x[0] > 1]
    if not results:
        return "No trial moved magnetic1, so there is no tool-use video."
    results.sort(key=lambda x: (x[1].condition.noise != 0, -x[0]))
    _, result, trial = results[0]
    config = read_json(trial.path / "config.json")["env"]
    name = config["env"]
    try:
        env = make_env(name, noise=0.0, dmp=config["dmp"], seed=0)
    except Exception as error:  # noqa: BLE001 - the report says why in one line
        return f"Video not rendered: the {name} environment is unavailable ({error})."
    if not hasattr(env, "render_video"):
        return f"Video not rendered: the {name} environment cannot render."
    arrays = read_arrays(trial.path, ("motor", "sensory"))
    dims = env.layout.final_position("magnetic1")
    rest_end = env.execute(np.zeros(env.motor_dim))[dims]
    moved = np.linalg.norm(arrays["sensory"][:, dims] - rest_end, axis=1)
    for t in np.argsort(-moved, kind="stable")[:candidates]:
        if moved[t] <= 0.05:
            break
        m = arrays["motor"][t]
        try:
            distance = np.linalg.norm(env.execute(m)[dims] - rest_end)
            if distance <= 0.05:
                continue
            env.render_video(m, path, fps=25, size=(480, 480))
        except Exception as error:  # noqa: BLE001
            return f"Video not rendered: {type(error).__name__}: {error}."
        return (f"[{path.name}]({path.name}): iteration {t} of {result.condition.name} trial "
                f"{trial.spec.index}, re-executed without noise in the {name} environment: "
                f"magnetic1 moved by {distance:.2f}.")
    return ("Video not rendered: none of the movements that moved magnetic1 in "
            f"{result.condition.name} trial {trial.spec.index} moves it without noise.")


# ---------------------------------------------------------------------------------------------
# The report

def _study_lines(study: Study, conditions: list[ConditionResult]) -> list[str]:
    envs = sorted({c.env for c in study.conditions})
    dmps = sorted({c.dmp for c in study.conditions})
    trials = sorted({c.trials for c in study.conditions})
    iterations = sorted({c.iterations for c in study.conditions})
    done = sum(len(r.trials) for r in conditions)
    planned = sum(r.planned for r in conditions)
    e = study.evaluation

    def join(values):
        return ", ".join(str(v) for v in values)

    versions = next((t.versions for r in conditions for t in r.trials), {})
    software = ", ".join(f"{k} {versions[k]}" for k in ("macob", "python", "numpy", "scipy",
                                                          "mujoco") if k in versions)
    lines = [
        f"Produced by the **{join(envs)}** environment, DMP variant **{join(dmps)}**, "
        f"**{join(trials)}** trials per condition of **{join(iterations)}** iterations, "
        f"{len(study.conditions)} conditions; competence on the first {e.goals} of the "
        f"{paper.PAPER_GOALS} shared goals ({', '.join(e.models)} exploitation, noise-free, "
        f"checkpoints at {', '.join(f'{f:.0%}' for f in e.checkpoints)} of the iterations).",
        "",
        f"Trials finished and evaluated: **{done} of {planned}**."
        + (f" Software of the trials: {software}." if software else "")]
    if done < planned:
        missing = [label for r in conditions for label in r.unfinished]
        lines.append(f"Missing (not yet finished or evaluated): {', '.join(missing[:10])}"
                     f"{' ...' if len(missing) > 10 else ''}. Run the same `macob sweep` "
                     "command to complete them, then this report again.")
    if trials != [paper.PAPER_TRIALS] or iterations != [paper.PAPER_ITERATIONS]:
        lines.append("")
        lines.append(f"The paper's values are for {paper.PAPER_TRIALS} trials of "
                     f"{paper.PAPER_ITERATIONS:,} iterations; with fewer iterations expect fewer "
                     "cells and larger errors.")
    return lines


def write_report(out: str | Path, video: bool = True) -> Path:
    """Write report.md and its CSV / PNG / MP4 files into the sweep directory `out`."""
    out = Path(out)
    study, conditions = collect(out)
    models = study.evaluation.models
    t1, t2 = table_i_rows(conditions), table_ii_rows(conditions, models)
    tests = claim_rows(conditions, models)
    trial_rows = [{"condition": r.condition.name, "architecture": r.condition.arch,
                   "noise": r.condition.noise, "index": t.spec.index, "seed": t.spec.seed,
                   **{f"cells_{s}": t.cells[s] for s in TABLE_SPACES},
                   **{f"median_error_{m}": float(np.median(t.final_errors(m))) for m in models},
                   "explore_seconds": t.explore_seconds, "evaluate_seconds": t.evaluate_seconds}
                  for r in conditions for t in r.trials]
    e_curves = exploration_curve_rows(conditions)
    c_curves = competence_curve_rows(conditions, models)
    files = {"table1.csv": t1, "table2.csv": t2, "mannwhitney.csv": tests,
             "trials.csv": trial_rows, "exploration_curves.csv": e_curves,
             "competence_curves.csv": c_curves}
    for name, rows in files.items():
        write_text(out / name, to_csv(rows))

    figures = {
        "fig3": figure_end_positions(conditions, out / "fig3_end_positions.png"),
        "fig4": figure_interests(conditions, out / "fig4_interests.png"),
        "exploration": figure_exploration(conditions, out / "exploration.png"),
        "competence": figure_competence(c_curves, conditions, models, out / "competence.png"),
    }
    if video:
        video_line = render_tool_use(conditions, out / VIDEO)
    else:
        video_line = "Video not rendered (disabled)."

    md = [f"# macob report: {study.name}", ""]
    if study.description:
        md += [study.description, ""]
    md += _study_lines(study, conditions) + [""]
    md += ["## Table I: exploration of the spaces of interest", "",
           "Cells reached in magnetic1 and hookloop1 ([-2, 2]^d grid over their d-D spaces: 6-D in "
           "the 2-D scene, 9-D in the 3-D one; 10 bins per dimension), "
           "pooled over the two spaces and the trials; min, Q1, median, Q3, max truncated to "
           "integers. *paper*: Forestier & Oudeyer 2016, Table I.", ""]
    md.append(_md_table(
        ["architecture", "noise", "trials", "min", "Q1", "median", "Q3", "max",
         "paper min", "paper Q1", "paper median", "paper Q3", "paper max"],
        [[r["architecture"], noise_label(r["noise"]), r["trials"], r["min"], r["q1"],
          r["median"], r["q3"], r["max"], r["paper_min"], r["paper_q1"], r["paper_median"],
          r["paper_q3"], r["paper_max"]] for r in t1]))
    md += ["", "## Table II: competence", "",
           "Median competence error (L2 distance between goal and reached final position, raw "
           "units) at the last checkpoint, pooled over the two spaces, the goals and the "
           "trials; executed in the noise-free environment. *paper*: Table II.", ""]
    header = ["architecture", "noise", "trials"]
    for m in models:
        header += [f"{m} exploitation", f"paper {m}"]
    md.append(_md_table(header, [
        [r["architecture"], noise_label(r["noise"]), r["trials"]]
        + [v for m in models for v in (r[m], r[f"paper_{m}"])] for r in t2]))
    md += ["", "## Statistics: the comparisons the paper reports", "",
           "One-sided Mann-Whitney U tests (`scipy.stats.mannwhitneyu`, alternative \"less\") on "
           "the pooled values: Table I cells (the first condition reaching fewer), Table II "
           "errors (the first condition with the smaller error). *agrees*: p below the paper's "
           "bound.", ""]
    if tests:
        md.append(_md_table(
            ["table", "claim", "noise", "model", "pairs", "largest p (weakest pair)", "paper",
             "agrees"], _claim_summary(tests)))
        agree = sum(r["agrees"] for r in tests)
        md += ["", f"{agree} of {len(tests)} pairwise comparisons reach the paper's "
               "significance level (every pair with its U and p: mannwhitney.csv)."]
    else:
        md.append("None of the paper's comparisons can be made with the conditions present.")
    md += ["", "## Figures", ""]
    captions = {
        "fig3": "Fig. 3: end positions of magnetic1 (blue) and hookloop1 (red) at every "
                "iteration of one trial per architecture (the noise-free condition's first "
                "trial).",
        "fig4": "Fig. 4: interest of each module along the iterations of an AMB trial.",
        "exploration": "Cells reached vs iterations (median and Q1-Q3 band over the trials and "
                       "the two spaces) per architecture.",
        "competence": "Median competence error vs iterations (pooled), with the Q1-Q3 band of "
                      "the per-trial medians.",
    }
    for key, name in figures.items():
        if name:
            md += [f"![{key}]({name})", "", captions[key], ""]
    md += ["## Video", "", video_line, ""]
    md += _runtime_lines(conditions, read_json(out / "sweep.json").get("runs", []))
    md += ["## Files", "", ", ".join(f"[{name}]({name})" for name in files), ""]
    report = out / "report.md"
    write_text(report, "\n".join(md))
    write_json(out / "report.json", {"figures": figures, "video": video_line,
                                     "files": list(files),
                                     "trials": sum(len(r.trials) for r in conditions)})
    return report


def _claim_summary(tests: list[dict]) -> list[list]:
    """One row per (claim, noise, model): how many pairs agree and the weakest pair."""
    groups: dict[tuple, list[dict]] = {}
    for row in tests:
        key = (row["table"], row["claim"], row["noise"], row["model"], row["setting"])
        groups.setdefault(key, []).append(row)
    rows = []
    for (table, claim, noise, model, _), group in groups.items():
        worst = max(group, key=lambda r: r["p"])
        agree = sum(r["agrees"] for r in group)
        rows.append([table, claim, noise, model or "–", len(group),
                     f"{format_p(worst['p'])} ({worst['lower']} vs {worst['higher']})",
                     f"< {worst['paper_p_below']:g}",
                     "yes" if agree == len(group) else
                     "no" if len(group) == 1 else f"{agree} of {len(group)} pairs"])
    return rows


def _runtime_lines(conditions, history: list[dict]) -> list[str]:
    lines = []
    worked = [run for run in history if run["ran"]]
    if worked:
        lines = ["## Run time", "", "Sweep runs that ran trials (wall time):", ""]
        lines += [f"* {run['finished']}: {run['seconds']:.0f} s on {run['executor']} "
                  f"({run['host']}), {run['ran']} trials run, {run['skipped']} skipped, "
                  f"{run['failed']} failed" for run in worked]
        lines.append("")
    rows = []
    for result in conditions:
        explore = [t.explore_seconds for t in result.trials if t.explore_seconds]
        evaluate = [t.evaluate_seconds for t in result.trials if t.evaluate_seconds]
        if explore or evaluate:
            rows.append([result.condition.name, result.condition.env,
                         result.condition.iterations,
                         float(np.median(explore)) if explore else None,
                         float(np.median(evaluate)) if evaluate else None])
    if not rows:
        return lines
    return (lines or ["## Run time", ""]) + [
            "Median seconds per trial, for trials explored in one go (resumed trials excluded).",
            "", _md_table(["condition", "env", "iterations", "explore s", "evaluate s"],
                          [[r[0], r[1], r[2], _fmt(r[3], 1), _fmt(r[4], 1)] for r in rows]),
            ""]


def main_summary(out: str | Path) -> str:
    """One paragraph naming where the report's tables and figures are."""
    out = Path(out)
    info = json.loads((out / "report.json").read_text())
    figures = [name for name in info["figures"].values() if name]
    return (f"report: {out / 'report.md'} ({info['trials']} trials)\n"
            f"tables: {', '.join(str(out / f) for f in info['files'][:3])}\n"
            f"figures: {', '.join(str(out / f) for f in figures)}\n"
            f"video: {info['video']}")
