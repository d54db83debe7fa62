"""The report's figures (matplotlib, written as PNG).

    fig3_end_positions.png    end positions of magnetic1 and hookloop1 over one trial per arch
    fig4_interests.png        interest of every module vs iterations, median over the AMB trials
    exploration.png           cells vs iterations per architecture, quartile bands
    competence.png            median competence error vs iterations (log axis)

Each `plot_*` returns a Figure (None when there is nothing to draw); each `figure_*` writes it
and returns its file name (None when there is no figure). Positions are in arm lengths.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from macob.evaluate.exploration import TABLE_SPACES
from macob.exploration.store import TrialStore
from macob.layout import SensoryLayout, layout_of
from macob.report.results import ConditionResult, TrialResult
from macob.report.tables import noise_title
from macob.scene import Scene, load_scene, resolve_scene

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn (`pyplot`)
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

Conditions = Sequence[ConditionResult]


def pyplot() -> ModuleType:
    """pyplot on the Agg backend, imported lazily: a backend is chosen only when a figure is
    drawn, and the CLI starts without it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


FAMILY_COLOURS = {
    "hand": "Reds",
    "stick": "Purples",
    "magnetic": "Blues",
    "hookloop": "Greens",
    "animal": "Oranges",
    "static": "Greys",
}  # one matplotlib colour map per kind
OBJECT_COLOURS = {"magnetic": "tab:blue", "hookloop": "tab:green"}
ARCH_STYLES = {  # flat architectures dashed, modular solid; RMB light, AMB dark
    "RmB": {"color": "0.45", "ls": ":"},
    "F-NN-RGB": {"color": "#e69f00", "ls": "--"},
    "F-LWLR-RGB": {"color": "#a0522d", "ls": "--"},
    "M-NN-RMB": {"color": "#74a9e0", "ls": "-"},
    "M-NN-AMB": {"color": "#1f4e9c", "ls": "-"},
    "M-LWLR-RMB": {"color": "#7fc97f", "ls": "-"},
    "M-LWLR-AMB": {"color": "#1b7a34", "ls": "-"},
}
UNITS = "arm lengths"  # positions: the arm is 1.0 long


def _pick(
    conditions: Conditions, archs: Sequence[str], prefer_noise: float = 0.0
) -> tuple[ConditionResult, TrialResult]:
    """The first trial of the first condition with one of `archs`, noise-free first."""
    for arch in archs:
        candidates = [r for r in conditions if r.condition.arch == arch and r.trials]
        candidates.sort(key=lambda r: (r.condition.noise != prefer_noise,))
        if candidates:
            return candidates[0], candidates[0].trials[0]
    raise ValueError(f"no trial of {', '.join(archs)} among the conditions")


def _trial_scene(trial: TrialResult) -> tuple[Scene, SensoryLayout]:
    scene = load_scene(resolve_scene(TrialStore(trial.path).config()["env"], trial.path))
    return scene, layout_of(scene)


def plot_end_positions(conditions: Conditions) -> Figure | None:
    """Fig. 3 as a matplotlib Figure (None without trials): one panel per architecture."""
    archs = list(dict.fromkeys(r.condition.arch for r in conditions if r.trials))
    if not archs:
        return None
    plt = pyplot()
    cols = min(4, len(archs))
    rows = -(-len(archs) // cols)
    height = 3.6 * rows + 0.8  # inches: the panels, the legend below, the title above
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, height), squeeze=False)
    for ax in axes.ravel()[len(archs) :]:
        ax.axis("off")
    for ax, arch in zip(axes.ravel(), archs, strict=False):
        result, trial = _pick(conditions, [arch])
        scene, layout = _trial_scene(trial)
        sensory = TrialStore(trial.path).load(("sensory",))["sensory"]
        reach = plt.Circle(
            scene.arm.base[:2],
            sum(scene.arm.lengths),
            fill=False,
            ls="--",
            lw=0.8,
            color="0.6",
            label="the hand's reach",
        )
        ax.add_patch(reach)
        ax.plot(*scene.arm.base[:2], "k+", ms=8, mew=1.5, label="arm base")
        for i, stick in enumerate(scene.sticks):
            ends = np.array([stick.handle, stick.end])
            ax.plot(
                ends[:, 0],
                ends[:, 1],
                color="0.55",
                lw=2.5,
                solid_capstyle="round",
                label="sticks at rest" if i == 0 else None,
            )
        moved = []
        for space in TABLE_SPACES:
            item = next(i for i in scene.items if i.name == space)
            colour = OBJECT_COLOURS.get(item.kind or "", "tab:red")
            xy = sensory[:, layout.final_position(space)]
            still = np.all(np.abs(xy - item.position) < 1e-6, axis=1)
            ax.scatter(
                xy[~still, 0],
                xy[~still, 1],
                s=10,
                alpha=0.6,
                color=colour,
                lw=0,
                label=f"{space}: end position after a movement",
            )
            ax.scatter(
                *item.position[:2],
                s=90,
                marker="s",
                facecolor="none",
                edgecolor=colour,
                lw=1.6,
                zorder=3,
                label=f"{space} at rest (not moved: {still.sum()} movements)",
            )
            moved.append(f"{space} {int((~still).sum())}")
        noise = "" if result.condition.noise == 0 else f", {noise_title(result.condition.noise)}"
        ax.set(
            xlim=(-1.6, 1.6),
            ylim=(-1.6, 1.6),
            aspect="equal",
            xlabel=f"x ({UNITS})",
            ylabel=f"y ({UNITS})",
            title=f"{arch}{noise}, trial {trial.spec.index}",
        )
        ax.text(
            0.02,
            0.02,
            "times moved: " + ", ".join(moved),
            transform=ax.transAxes,
            fontsize=6.5,
            color="0.3",
        )
        ax.tick_params(labelsize=7)
        ax.title.set_fontsize(9)
        ax.xaxis.label.set_fontsize(8)
        ax.yaxis.label.set_fontsize(8)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    labels = [
        label.split(" (not moved")[0]
        + (" (where it stays when not moved)" if label.endswith("movements)") else "")
        for label in labels
    ]
    fig.legend(
        handles, labels, loc="lower center", ncol=3, fontsize=7.5, markerscale=1.5, frameon=False
    )
    fig.suptitle(
        f"Fig. 3: end positions of {' and '.join(TABLE_SPACES)} at every iteration of "
        f"one trial per architecture ({UNITS})",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.75 / height, 1, 1 - 0.15 / height), h_pad=2.5)
    return fig


def figure_end_positions(conditions: Conditions, path: Path) -> str | None:
    """Fig. 3: final positions of magnetic1 and hookloop1 at every iteration of one trial."""
    return save_figure(plot_end_positions(conditions), path)


def module_colours(scene: Scene, names: Iterable[str]) -> dict[str, tuple]:
    """One colour per module: a shade of its kind's colour family (FAMILY_COLOURS)."""
    plt = pyplot()
    families: dict[str, list[str]] = {}
    for name in names:
        families.setdefault(scene.family(name), []).append(name)
    colours: dict[str, tuple] = {}
    for family, members in families.items():
        cmap = plt.get_cmap(FAMILY_COLOURS[family])
        shades = np.linspace(0.9, 0.6, len(members)) if len(members) > 1 else [0.75]
        colours.update({name: cmap(shade) for name, shade in zip(members, shades, strict=True)})
    return colours


INTEREST_POINTS = 500  # iterations kept per trial for Fig. 4


def _interest_curves(result: ConditionResult) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The interests of every trial of a condition at INTEREST_POINTS even iterations:
    (x (P,), interests (trials, P, modules), module names)."""
    stores = [TrialStore(t.path) for t in result.trials]
    names = stores[0].config()["modules"]
    n = min(s.state().iterations for s in stores)
    x = np.unique(np.linspace(1, n, INTEREST_POINTS).round().astype(int))
    curves = np.stack([s.load(("interest",))["interest"][x - 1] for s in stores])
    return x, curves, names


def plot_interests(conditions: Conditions) -> Figure | None:
    """Fig. 4 across trials as a matplotlib Figure (None without an AMB trial): per active
    condition, every module's median interest over the trials with its Q1-Q3 band."""
    active = [r for r in conditions if r.condition.arch in ("M-NN-AMB", "M-LWLR-AMB") and r.trials]
    if not active:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(
        len(active), 1, figsize=(9, 3.2 * len(active)), squeeze=False, sharex=True
    )
    for ax, result in zip(axes[:, 0], active, strict=True):
        x, curves, names = _interest_curves(result)
        scene, _ = _trial_scene(result.trials[0])
        colours = module_colours(scene, names)
        q1, median, q3 = np.percentile(curves, [25, 50, 75], axis=0)
        for i, name in enumerate(names):
            label = scene.label(name)
            label = f"{label} ({name})" if label != name else label
            if curves[:, :, i].max() > 0:
                _band(
                    ax,
                    x,
                    median[:, i],
                    q1[:, i],
                    q3[:, i],
                    label,
                    alpha=0.2,
                    lw=1.3,
                    color=colours[name],
                )
            else:
                ax.plot(
                    x,
                    median[:, i],
                    lw=0.8,
                    ls="--",
                    color=colours[name],
                    label=f"{label} (always 0)",
                )
        ax.set_ylabel("interest", fontsize=8)
        ax.set_title(
            f"{result.condition.arch}, {noise_title(result.condition.noise)}: median "
            f"over {len(result.trials)} trials, Q1-Q3 band",
            fontsize=9,
        )
    axes[-1, 0].set_xlabel("iterations")
    axes[0, 0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle("Fig. 4: interest (learning progress) of each module", fontsize=10)
    fig.tight_layout()
    return fig


def figure_interests(conditions: Conditions, path: Path) -> str | None:
    """Fig. 4: interest of every module along the iterations, across the AMB trials."""
    return save_figure(plot_interests(conditions), path)


def _by_noise(conditions: Conditions) -> tuple[list[float], dict[float, list[ConditionResult]]]:
    noises = sorted({r.condition.noise for r in conditions if r.trials})
    return noises, {
        n: [r for r in conditions if r.condition.noise == n and r.trials] for n in noises
    }


def _arch_legend(fig: Figure, axes: np.ndarray) -> None:
    """One legend for the figure, right of the panels: each architecture once."""
    found: dict[str, Any] = {}
    for ax in np.ravel(axes):
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            found.setdefault(label, handle)
    order = [a for a in ARCH_STYLES if a in found] + [a for a in found if a not in ARCH_STYLES]
    fig.legend(
        [found[a] for a in order],
        order,
        loc="center left",
        bbox_to_anchor=(0.995, 0.5),
        fontsize=8,
        frameon=False,
    )


def plot_exploration(conditions: Conditions) -> Figure | None:
    """Cells reached vs iterations, one panel per noise level (shared y-axis); a Figure."""
    noises, by_noise = _by_noise(conditions)
    if not noises:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(
        1, len(noises), figsize=(5.2 * len(noises), 4), squeeze=False, sharey=True
    )
    for ax, noise in zip(axes[0], noises, strict=True):
        for result in by_noise[noise]:
            x = result.trials[0].curve_x
            curves = np.array([t.curves[s] for t in result.trials for s in TABLE_SPACES])
            q1, median, q3 = np.percentile(curves, [25, 50, 75], axis=0)
            _band(
                ax,
                x,
                median,
                q1,
                q3,
                result.condition.arch,
                alpha=0.15,
                lw=1.6,
                **ARCH_STYLES.get(result.condition.arch, {}),
            )
        ax.set(xlabel="iterations", title=f"Exploration, {noise_title(noise)}")
        ax.title.set_fontsize(11)
    axes[0, 0].set_ylabel(f"cells reached ({', '.join(TABLE_SPACES)})")
    fig.tight_layout()
    _arch_legend(fig, axes)
    return fig


def figure_exploration(conditions: Conditions, path: Path) -> str | None:
    return save_figure(plot_exploration(conditions), path)


def save_figure(fig: Figure | None, path: Path) -> str | None:
    """Write a figure as PNG, free it, and return its file name (for the report's links); with
    no figure, remove the file an earlier report may have left."""
    if fig is None:
        path.unlink(missing_ok=True)
        return None
    fig.savefig(path, dpi=110, bbox_inches="tight")
    pyplot().close(fig)
    return path.name


def _band(
    ax: Axes,
    x: ArrayLike,
    median: ArrayLike,
    q1: ArrayLike,
    q3: ArrayLike,
    label: str,
    alpha: float,
    **line_style: Any,
) -> None:
    """A median line with its Q1-Q3 band in the line's colour."""
    (line,) = ax.plot(x, median, label=label, **line_style)
    ax.fill_between(x, q1, q3, color=line.get_color(), alpha=alpha, lw=0)


def plot_competence(
    curve_rows: list[dict], conditions: Conditions, models: Sequence[str]
) -> Figure | None:
    """Median competence error vs iterations: a row per model, a column per noise level, one
    y-axis for all panels; a Figure, or None when there is no curve to draw (no conditions, or
    a single checkpoint, whose values are Table II)."""
    noises, by_noise = _by_noise(conditions)
    if not noises or len({r["iterations"] for r in curve_rows}) < 2:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(
        len(models),
        len(noises),
        figsize=(5.2 * len(noises), 3.6 * len(models)),
        squeeze=False,
        sharex=True,
        sharey=True,
    )
    for i, model in enumerate(models):
        for j, noise in enumerate(noises):
            ax = axes[i, j]
            for result in by_noise[noise]:
                rows = [
                    r
                    for r in curve_rows
                    if r["condition"] == result.condition.name and r["model"] == model
                ]
                _band(
                    ax,
                    [r["iterations"] for r in rows],
                    [r["median"] for r in rows],
                    [r["trial_median_q1"] for r in rows],
                    [r["trial_median_q3"] for r in rows],
                    result.condition.arch,
                    alpha=0.12,
                    marker="o",
                    ms=3,
                    **ARCH_STYLES.get(result.condition.arch, {}),
                )
            ax.set_title(f"{model} exploitation, {noise_title(noise)}", fontsize=11)
            if i == len(models) - 1:
                ax.set_xlabel("iterations")
            if j == 0:
                ax.set_ylabel(f"median error ({UNITS}, log)")
            ax.set_yscale("log")
    fig.tight_layout()
    _arch_legend(fig, axes)
    return fig


def figure_competence(
    curve_rows: list[dict], conditions: Conditions, models: Sequence[str], path: Path
) -> str | None:
    return save_figure(plot_competence(curve_rows, conditions, models), path)
