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
    tool_use.mp4              a captioned montage of the first tool and object discoveries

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
from macob.evaluate.claims import LENGTH_NOTE, central_claim_rows, paper_claim_rows, summarise
from macob.evaluate.competence import load_competence
from macob.evaluate.exploration import TABLE_SPACES
from macob.evaluate.stats import format_p, table_i_numbers
from macob.evaluate.summary import exploration_summary, read_arrays
from macob.explore.store import TrialStore
from macob.layout import layout_of
from macob.scene import load_scene
from macob.sweep_record import SWEEP_FILE, is_evaluated, read_sweep

VIDEO = "tool_use.mp4"


# ---------------------------------------------------------------------------------------------
# Per-trial summaries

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
    out = Path(out)
    study, specs = read_sweep(out)
    results = {c.name: ConditionResult(c, c.trials) for c in study.conditions}
    for spec in specs:
        path = out / spec.path
        result = results[spec.condition.name]
        if not is_evaluated(out, spec):
            result.unfinished.append(spec.label)
            continue
        config = read_json(path / "config.json")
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


FAMILY_COLOURS = {"hand": "Reds", "stick": "Purples", "magnetic": "Blues", "hookloop": "Greens",
                  "animal": "Oranges", "static": "Greys"}   # one matplotlib colour map per kind
OBJECT_COLOURS = {"magnetic": "tab:blue", "hookloop": "tab:green"}
ARCH_STYLES = {   # flat architectures dashed, modular solid; RMB light, AMB dark
    "RmB": {"color": "0.45", "ls": ":"},
    "F-NN-RGB": {"color": "#e69f00", "ls": "--"},
    "F-LWLR-RGB": {"color": "#a0522d", "ls": "--"},
    "M-NN-RMB": {"color": "#74a9e0", "ls": "-"},
    "M-NN-AMB": {"color": "#1f4e9c", "ls": "-"},
    "M-LWLR-RMB": {"color": "#7fc97f", "ls": "-"},
    "M-LWLR-AMB": {"color": "#1b7a34", "ls": "-"},
}
UNITS = "arm lengths"   # positions: the arm is 1.0 long


def noise_title(noise: float) -> str:
    """A panel title's words for a noise level: "no stick noise", "stick noise 0.1"."""
    return "no stick noise" if noise == 0 else f"stick noise {noise:g}"


def _pick(conditions: list[ConditionResult], archs, prefer_noise: float = 0.0):
    """The first trial of the first condition with one of `archs`, noise-free first."""
    for arch in archs:
        candidates = [r for r in conditions if r.condition.arch == arch and r.trials]
        candidates.sort(key=lambda r: (r.condition.noise != prefer_noise,))
        if candidates:
            return candidates[0], candidates[0].trials[0]
    return None, None


def _trial_scene(trial: TrialResult):
    scene = load_scene(read_json(trial.path / "config.json")["env"]["scene"])
    return scene, layout_of(scene)


def plot_end_positions(conditions):
    """Fig. 3 as a matplotlib Figure (None without trials): one panel per architecture."""
    archs = list(dict.fromkeys(r.condition.arch for r in conditions if r.trials))
    if not archs:
        return None
    plt = _plt()
    cols = min(4, len(archs))
    rows = -(-len(archs) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 3.5 * rows + 0.6), squeeze=False)
    for ax in axes.ravel()[len(archs):]:
        ax.axis("off")
    for ax, arch in zip(axes.ravel(), archs, strict=False):
        result, trial = _pick(conditions, [arch])
        scene, layout = _trial_scene(trial)
        sensory = read_arrays(trial.path, ("sensory",))["sensory"]
        reach = plt.Circle(scene.arm.base[:2], sum(scene.arm.lengths), fill=False, ls="--", lw=0.8,
                           color="0.6", label="the hand's reach")
        ax.add_patch(reach)
        ax.plot(*scene.arm.base[:2], "k+", ms=8, mew=1.5, label="arm base")
        for i, stick in enumerate(scene.sticks):
            ends = np.array([stick.handle, stick.end])
            ax.plot(ends[:, 0], ends[:, 1], color="0.55", lw=2.5, solid_capstyle="round",
                    label="sticks at rest" if i == 0 else None)
        moved = []
        for space in TABLE_SPACES:
            item = next(i for i in scene.items if i.name == space)
            colour = OBJECT_COLOURS.get(item.kind, "tab:red")
            xy = sensory[:, layout.final_position(space)]
            still = np.all(np.abs(xy - item.position) < 1e-6, axis=1)
            ax.scatter(xy[~still, 0], xy[~still, 1], s=10, alpha=0.6, color=colour, lw=0,
                       label=f"{space}: end position after a movement")
            ax.scatter(*item.position[:2], s=90, marker="s", facecolor="none",
                       edgecolor=colour, lw=1.6, zorder=3,
                       label=f"{space} at rest (not moved: {still.sum()} movements)")
            moved.append(f"{space} {int((~still).sum())}")
        noise = "" if result.condition.noise == 0 else f", {noise_title(result.condition.noise)}"
        ax.set(xlim=(-1.6, 1.6), ylim=(-1.6, 1.6), aspect="equal", xlabel=f"x ({UNITS})",
               ylabel=f"y ({UNITS})", title=f"{arch}{noise}, trial {trial.spec.index}")
        ax.text(0.02, 0.02, "times moved: " + ", ".join(moved), transform=ax.transAxes,
                fontsize=6.5, color="0.3")
        ax.tick_params(labelsize=7)
        ax.title.set_fontsize(9)
        ax.xaxis.label.set_fontsize(8)
        ax.yaxis.label.set_fontsize(8)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    labels = [label.split(" (not moved")[0] + (" (where it stays when not moved)"
                                                if label.endswith("movements)") else "")
              for label in labels]
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=7.5, markerscale=1.5,
               frameon=False)
    fig.suptitle(f"Fig. 3: end positions of {' and '.join(TABLE_SPACES)} at every iteration of "
                 f"one trial per architecture ({UNITS})", fontsize=10)
    fig.tight_layout(rect=(0, 0.5 / (3.5 * rows + 0.6), 1, 1))
    return fig


def figure_end_positions(conditions, path: Path) -> str | None:
    """Fig. 3: final positions of magnetic1 and hookloop1 at every iteration of one trial."""
    return _save(plot_end_positions(conditions), path)


def module_colours(scene, names) -> dict[str, tuple]:
    """One colour per module: a shade of its kind's colour family (FAMILY_COLOURS)."""
    plt = _plt()
    families: dict[str, list[str]] = {}
    for name in names:
        families.setdefault(scene.family(name), []).append(name)
    colours = {}
    for family, members in families.items():
        cmap = plt.get_cmap(FAMILY_COLOURS[family])
        shades = np.linspace(0.9, 0.6, len(members)) if len(members) > 1 else [0.75]
        colours.update({name: cmap(shade) for name, shade in zip(members, shades, strict=True)})
    return colours


def plot_interests(conditions):
    """Fig. 4 as a matplotlib Figure (None without an AMB trial): every module's interest."""
    result, trial = _pick(conditions, ["M-NN-AMB", "M-LWLR-AMB"])
    if trial is None:
        return None
    interests = read_arrays(trial.path, ("interest",))["interest"]
    names = read_json(trial.path / "config.json")["modules"]
    scene, _ = _trial_scene(trial)
    colours = module_colours(scene, names)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 4.2))
    step = max(1, len(interests) // 2000)
    x = np.arange(1, len(interests) + 1)[::step]
    for i, name in enumerate(names):
        label = scene.label(name)
        if label != name:
            label = f"{label} ({name})"
        if interests[:, i].max() > 0:
            ax.plot(x, interests[::step, i], lw=1.4, label=label, color=colours[name])
        else:
            ax.plot(x, interests[::step, i], lw=0.8, ls="--", color=colours[name],
                    label=f"{label} (always 0)")
    noise = noise_title(result.condition.noise)
    ax.set(xlabel="iterations", ylabel="interest (learning progress)",
           title=f"Fig. 4: interest of each module, {result.condition.arch}, {noise}, "
                 f"trial {trial.spec.index}")
    ax.title.set_fontsize(10)
    ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return fig


def figure_interests(conditions, path: Path) -> str | None:
    """Fig. 4: interest of every module along the iterations of an AMB trial."""
    return _save(plot_interests(conditions), path)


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


def _arch_legend(fig, axes):
    """One legend for the figure, right of the panels: each architecture once."""
    found = {}
    for ax in np.ravel(axes):
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            found.setdefault(label, handle)
    order = [a for a in ARCH_STYLES if a in found] + [a for a in found if a not in ARCH_STYLES]
    fig.legend([found[a] for a in order], order, loc="center left", bbox_to_anchor=(0.995, 0.5),
               fontsize=8, frameon=False)


def plot_exploration(conditions):
    """Cells reached vs iterations, one panel per noise level (shared y-axis); a Figure."""
    noises, by_noise = _by_noise(conditions)
    if not noises:
        return None
    plt = _plt()
    fig, axes = plt.subplots(1, len(noises), figsize=(5.2 * len(noises), 4), squeeze=False,
                             sharey=True)
    for ax, noise in zip(axes[0], noises, strict=True):
        for result in by_noise[noise]:
            x = result.trials[0].curve_x
            curves = np.array([t.curves[s] for t in result.trials for s in TABLE_SPACES])
            q1, median, q3 = np.percentile(curves, [25, 50, 75], axis=0)
            _band(ax, x, median, q1, q3, result.condition.arch, alpha=0.15, lw=1.6,
                  **ARCH_STYLES.get(result.condition.arch, {}))
        ax.set(xlabel="iterations", title=f"Exploration, {noise_title(noise)}")
        ax.title.set_fontsize(11)
    axes[0, 0].set_ylabel(f"cells reached ({', '.join(TABLE_SPACES)})")
    fig.tight_layout()
    _arch_legend(fig, axes)
    return fig


def figure_exploration(conditions, path: Path) -> str | None:
    return _save(plot_exploration(conditions), path)


def _save(fig, path: Path) -> str | None:
    """Write a figure as PNG, free it, and return its file name (for the report's links)."""
    if fig is None:
        return None
    fig.savefig(path, dpi=110, bbox_inches="tight")
    _plt().close(fig)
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


def plot_competence(curve_rows, conditions, models):
    """Median competence error vs iterations: a row per model, a column per noise level, one
    y-axis for all panels; a Figure."""
    noises, by_noise = _by_noise(conditions)
    if not noises or not curve_rows:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(models), len(noises),
                             figsize=(5.2 * len(noises), 3.6 * len(models)), squeeze=False,
                             sharex=True, sharey=True)
    for i, model in enumerate(models):
        for j, noise in enumerate(noises):
            ax = axes[i, j]
            for result in by_noise[noise]:
                rows = [r for r in curve_rows if r["condition"] == result.condition.name
                        and r["model"] == model]
                _band(ax, [r["iterations"] for r in rows], [r["median"] for r in rows],
                      [r["trial_median_q1"] for r in rows], [r["trial_median_q3"] for r in rows],
                      result.condition.arch, alpha=0.12, marker="o", ms=3,
                      **ARCH_STYLES.get(result.condition.arch, {}))
            ax.set_title(f"{model} exploitation, {noise_title(noise)}", fontsize=11)
            if i == len(models) - 1:
                ax.set_xlabel("iterations")
            if j == 0:
                ax.set_ylabel(f"median error ({UNITS})")
    fig.tight_layout()
    _arch_legend(fig, axes)
    return fig


def figure_competence(curve_rows, conditions, models, path: Path) -> str | None:
    return _save(plot_competence(curve_rows, conditions, models), path)


# ---------------------------------------------------------------------------------------------
# Video

def render_tool_use(conditions, path: Path, candidates: int = 20) -> str:
    """Render the tool-use montage (macob.evaluate.montage) to an mp4; one line for the report.

    The trial: noise-free conditions first, the one whose spaces of interest have the most
    cells reached (both objects moved first). Its first movements that moved each tool and
    object are re-executed in its environment without noise and shown if they still move it.
    """
    from macob.envs import make_env
    from macob.evaluate import montage  # rendering (OpenGL) only when a video is asked for

    trials = [(r, t) for r in conditions for t in r.trials]
    if not trials:
        return "No finished trial, so there is no tool-use video."
    result, trial = min(trials, key=lambda rt: (
        rt[0].condition.noise != 0, -sum(rt[1].cells[s] > 1 for s in TABLE_SPACES),
        -sum(rt[1].cells.values())))
    config = read_json(trial.path / "config.json")["env"]
    name = config["env"]
    label = f"{result.condition.name} trial {trial.spec.index}"
    try:
        env = make_env(name, noise=0.0, dmp=config["dmp"], seed=0)
    except Exception as error:  # noqa: BLE001 - the report says why in one line
        return f"Video not rendered: the {name} environment is unavailable ({error})."
    if not hasattr(env, "render_frames"):
        return f"Video not rendered: the {name} environment cannot render."
    arrays = read_arrays(trial.path, ("motor", "sensory"))
    segments = montage.discoveries(env, arrays["motor"], arrays["sensory"],
                                   candidates=candidates)
    if not segments:
        return f"No movement of {label} moves a tool or an object, so there is no video."
    noise = noise_title(result.condition.noise)
    title = f"{result.condition.arch} ({noise}), trial {trial.spec.index}"
    try:
        montage.write_montage(env, segments, path, title)
    except Exception as error:  # noqa: BLE001
        return f"Video not rendered: {type(error).__name__}: {error}."
    firsts = "; ".join(f"iteration {s.iteration + 1}: "
                       f"{', '.join(env.scene.label(n) for n in s.first)}" for s in segments)
    return (f"[{path.name}]({path.name}): {len(segments)} movements of {label}, the first that "
            f"moved each tool and object ({firsts}), re-executed without noise in the {name} "
            "environment, each captioned and held a moment.")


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
    central = central_claim_rows(conditions, models)
    tests = paper_claim_rows(conditions, models)
    trial_rows = [{"condition": r.condition.name, "architecture": r.condition.arch,
                   "noise": r.condition.noise, "index": t.spec.index, "seed": t.spec.seed,
                   **{f"cells_{s}": t.cells[s] for s in TABLE_SPACES},
                   **{f"median_error_{m}": float(np.median(t.final_errors(m))) for m in models},
                   "explore_seconds": t.explore_seconds, "evaluate_seconds": t.evaluate_seconds}
                  for r in conditions for t in r.trials]
    e_curves = exploration_curve_rows(conditions)
    c_curves = competence_curve_rows(conditions, models)
    files = {"table1.csv": t1, "table2.csv": t2,
             "mannwhitney.csv": [{"source": "central", **r} for r in central]
             + [{"source": "paper", **r} for r in tests],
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
           "Median competence error (L2 distance between goal and reached final position, in "
           "the arm's units: the arm is 1.0 long) at the last checkpoint, pooled over the two "
           "spaces, the goals and the trials; executed in the noise-free environment. "
           "*paper*: Table II.", ""]
    header = ["architecture", "noise", "trials"]
    for m in models:
        header += [f"{m} exploitation", f"paper {m}"]
    md.append(_md_table(header, [
        [r["architecture"], noise_label(r["noise"]), r["trials"]]
        + [v for m in models for v in (r[m], r[f"paper_{m}"])] for r in t2]))
    md += [""] + _claims_lines(study, central, tests)
    md += ["", "## Figures", ""]
    captions = {
        "fig3": "Fig. 3: end positions of magnetic1 (blue) and hookloop1 (green) at every "
                "iteration of one trial per architecture (the noise-free condition's first "
                "trial), in arm lengths; the squares are their rest positions, where they stay "
                "when a movement does not move them.",
        "fig4": "Fig. 4: interest of each module along the iterations of an AMB trial, one "
                "colour family per kind of module.",
        "exploration": "Cells reached vs iterations (median and Q1-Q3 band over the trials and "
                       "the two spaces) per architecture.",
        "competence": "Median competence error vs iterations (pooled), with the Q1-Q3 band of "
                      "the per-trial medians.",
    }
    for key, name in figures.items():
        if name:
            md += [f"![{key}]({name})", "", captions[key], ""]
    md += ["## Video", "", video_line, ""]
    md += _runtime_lines(conditions, read_json(out / SWEEP_FILE).get("runs", []))
    md += ["## Files", "", ", ".join(f"[{name}]({name})" for name in files), ""]
    report = out / "report.md"
    write_text(report, "\n".join(md))
    write_json(out / "report.json", {"figures": figures, "video": video_line,
                                     "files": list(files),
                                     "trials": sum(len(r.trials) for r in conditions)})
    return report


def _claims_lines(study: Study, central: list[dict], tests: list[dict]) -> list[str]:
    """The statistics section: the central claim, then the paper's comparisons, each with its
    verdict at this study's n."""
    short = any(c.iterations < paper.PAPER_ITERATIONS for c in study.conditions)
    header = ["table", "claim", "noise", "model", "pairs", "weakest pair: p", "smallest p at "
              "this n", "needed", "reproduces", "trials as units: largest p"]

    def table(rows):
        return _md_table(header, [
            [g.table, g.claim, g.noise, g.model or "–", g.pairs,
             f"{format_p(g.weakest['p'])} ({g.weakest['lower']} vs {g.weakest['higher']})",
             format_p(g.weakest["smallest_p"]), f"< {g.weakest['threshold']:g}",
             g.at_this_length, g.trials_p]
            for g in summarise(rows)])

    md = ["## Statistics", "",
          "One-sided Mann-Whitney U tests (`scipy.stats.mannwhitneyu`) on pooled values: Table I "
          "pools the cells of both spaces of every trial, Table II the errors of every goal of "
          "both spaces of every trial, each space and each goal counted as an independent value "
          "(as the paper does; the spaces and goals of one trial share its database, so these "
          "p-values overstate the evidence, Table II's most). *trials as units*: the same test "
          "on one value per trial (its mean cells over the two spaces, or its median error), "
          "exact with ties: the largest p over the claim's pairs, and the floor of that test "
          "(1 / C(2n, n) for n trials each). Positions and errors are in the arm's units (the "
          "arm is 1.0 long). "
          "*smallest p at this n*: the p-value of completely separated samples of these sizes; "
          "no data can give less. *reproduces*: **yes** when p is below what is needed; **yes "
          "at this n** when what is needed is below the smallest p these sizes allow (the "
          "paper's bounds came from 200 values per condition) and p < 0.05; **no** otherwise. "
          "Every pair with its U and p: mannwhitney.csv.", "",
          "### The central claim: modular architectures explore more and reach goals better", "",
          "Per noise level, the 4 modular architectures pooled against RmB, F-NN-RGB and "
          "F-LWLR-RGB pooled (p < 0.01), and every modular architecture against RmB and against "
          "F-NN-RGB (p < 0.05); Table II with NN exploitation.", ""]
    md.append(table(central) if central else "Not testable with the conditions present.")
    md += ["", "### The comparisons the paper reports as significant", ""]
    if not tests:
        return md + ["None of the paper's comparisons can be made with the conditions present.",
                     ""]
    md.append(table(tests))
    done = sum(r["verdict"] != "no" for r in tests)
    md += ["", f"{done} of {len(tests)} pairwise comparisons reproduce at this n."]
    if short:
        md += ["", LENGTH_NOTE]
    return md + [""]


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
