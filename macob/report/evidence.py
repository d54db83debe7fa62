"""The report's figures of the per-trial evidence against the paper (matplotlib, PNG).

    paper_ratios.png     forest plot: macob's median over the paper's, per condition, with its
                         cluster-bootstrap 95% interval over trials (Table I cells, Table II NN
                         and LWLR errors) and the tolerances
    trial_values.png     strip plots: every trial's Table I cells (both spaces) and its median
                         Table II NN error, beside the paper's five numbers (Table I) or median
    discoveries.png      per trial, the iteration of the first hand movement, stick grasp and
                         object moved (and, for model babbling, a stick module's interest passing
                         the hand's), by architecture, against the paper's story

Each `plot_*` returns a Figure (None when there is nothing to draw); each `figure_*` writes it
and returns its file name (None when there is none).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from macob.evaluate import paper
from macob.evaluate.discoveries import EVENTS, INTEREST
from macob.evaluate.samples import ConditionSample
from macob.report.figures import ARCH_STYLES, pyplot, save_figure
from macob.report.tables import TABLE_I_TOLERANCE, TABLE_II_FACTOR, noise_label, noise_title

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn (`pyplot`)
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

# The paper's story of the active architectures (iterations): sticks near 10k, objects near 20k.
PAPER_STORY = {"stick": 10_000, "object": 20_000}
RATIO_TICKS = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0)  # a narrow ratio axis
COARSE_TICKS = (0.01, 0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 10.0, 40.0)
EVENT_LABELS = {
    "hand": "first hand movement",
    "stick": "first stick grasp",
    "object": "first object moved",
    INTEREST: "stick interest passes the hand's",
}
EVENT_MARKERS = {"hand": "o", "stick": "s", "object": "^", INTEREST: "x"}
EVENT_COLOURS = {"hand": "tab:red", "stick": "tab:purple", "object": "tab:blue", INTEREST: "0.2"}


def _label(row: dict) -> str:
    return f"{row['architecture']} ({noise_label(row['noise'])})"


def _forest(ax: Axes, rows: list[dict], band: tuple[float, float], title: str) -> None:
    """One forest panel: a row per condition, its ratio and interval; hollow without one."""
    y = np.arange(len(rows))[::-1]
    ax.axvspan(*band, color="0.9", lw=0, zorder=0)
    ax.axvline(1.0, color="0.4", lw=0.8)
    for yi, row in zip(y, rows, strict=True):
        colour = ARCH_STYLES.get(row["architecture"], {}).get("color", "k")
        if row["ratio_ci_low"] is not None:
            ax.plot([row["ratio_ci_low"], row["ratio_ci_high"]], [yi, yi], color=colour, lw=2)
            ax.plot(row["ratio"], yi, "o", color=colour, ms=5)
        else:
            ax.plot(row["ratio"], yi, "o", mfc="white", mec=colour, ms=5)
    ax.set_yticks(y, [_label(r) for r in rows], fontsize=7.5)
    ax.set_xscale("log")
    low, high = ax.get_xlim()
    ticks = [t for t in (RATIO_TICKS if high / low < 4 else COARSE_TICKS) if low <= t <= high]
    ax.xaxis.set_minor_formatter(pyplot().NullFormatter())
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax.set_xlabel("macob median / paper median (log)", fontsize=8)
    ax.set_title(title, fontsize=9)
    ax.tick_params(axis="x", labelsize=7)


def plot_paper_ratios(t1: list[dict], t2: list[dict], models: Sequence[str]) -> Figure | None:
    """Forest plot of `tables.table_i_rows` and `table_ii_rows` ratios (None without any)."""
    panels = [
        (
            "Table I: cells",
            [r for r in t1 if r["ratio"] is not None],
            (1 - TABLE_I_TOLERANCE, 1 + TABLE_I_TOLERANCE),
        )
    ]
    panels += [
        (
            f"Table II: {m} error",
            [r for r in t2 if r["model"] == m and r["ratio"] is not None],
            (1 / TABLE_II_FACTOR, TABLE_II_FACTOR),
        )
        for m in models
    ]
    panels = [p for p in panels if p[1]]
    if not panels:
        return None
    plt = pyplot()
    height = 1.6 + 0.28 * max(len(rows) for _, rows, _ in panels)
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), height), squeeze=False)
    for ax, (title, rows, band) in zip(axes[0], panels, strict=True):
        _forest(ax, rows, band, title)
    missing = any(r["ratio_ci_low"] is None for _, rows, _ in panels for r in rows)
    fig.suptitle(
        "macob's medians over the paper's, 95% cluster-bootstrap intervals over "
        "trials; grey: the tolerance"
        + ("; hollow: no interval (no per-goal errors)" if missing else ""),
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def figure_paper_ratios(
    t1: list[dict], t2: list[dict], models: Sequence[str], path: Path
) -> str | None:
    """`plot_paper_ratios` written to `path` (PNG); its file name, or None without a figure."""
    return save_figure(plot_paper_ratios(t1, t2, models), path)


def _paper_box(ax: Axes, x: float, five: Sequence[float], width: float = 0.18) -> None:
    """The paper's five numbers drawn as a box at x: whiskers min-max, box Q1-Q3, median."""
    lo, q1, median, q3, hi = five
    ax.plot([x, x], [lo, q1], color="k", lw=0.8)
    ax.plot([x, x], [q3, hi], color="k", lw=0.8)
    ax.add_patch(pyplot().Rectangle((x - width / 2, q1), width, q3 - q1, fill=False, lw=0.9))
    ax.plot([x - width / 2, x + width / 2], [median, median], color="k", lw=1.6)


def plot_trial_values(samples: Sequence[ConditionSample]) -> Figure | None:
    """Strip plots per noise level: Table I cells of every trial and space beside the paper's
    five numbers, and each trial's median NN error beside the paper's median (None without
    trials)."""
    noises = sorted({s.condition.noise for s in samples if s.trials})
    if not noises:
        return None
    plt = pyplot()
    nn = any("NN" in s.trial_errors for s in samples if s.trials)
    fig, axes = plt.subplots(
        1 + nn, len(noises), figsize=(5.6 * len(noises), 3.6 * (1 + nn)), squeeze=False
    )
    jitter = np.random.default_rng(0)
    for j, noise in enumerate(noises):
        shown = [s for s in samples if s.condition.noise == noise and s.trials]
        for i, sample in enumerate(shown):
            colour = ARCH_STYLES.get(sample.condition.arch, {}).get("color", "k")
            cells = sample.pooled_cells()
            axes[0, j].scatter(
                i - 0.12 + jitter.uniform(-0.06, 0.06, cells.size),
                np.maximum(cells, 0.8),
                s=9,
                color=colour,
                alpha=0.8,
                lw=0,
            )
            five = paper.table_i(sample.condition.arch, noise)
            if five:
                _paper_box(axes[0, j], i + 0.18, five)
            if nn:
                errors = sample.per_trial("NN")
                axes[1, j].scatter(
                    i - 0.12 + jitter.uniform(-0.06, 0.06, errors.size),
                    errors,
                    s=9,
                    color=colour,
                    alpha=0.8,
                    lw=0,
                )
                published = paper.table_ii(sample.condition.arch, noise, "NN")
                if published:
                    axes[1, j].plot([i + 0.08, i + 0.28], [published] * 2, color="k", lw=1.6)
        names = [s.condition.arch for s in shown]
        for row in range(1 + nn):
            axes[row, j].set_xticks(range(len(names)), names, rotation=35, ha="right", fontsize=7.5)
            axes[row, j].set_yscale("log")
        axes[0, j].set_title(
            f"Table I, {noise_title(noise)}: cells per trial and space (dots), paper (box)",
            fontsize=8.5,
        )
        axes[0, j].set_ylabel("cells reached (log)", fontsize=8)
        if nn:
            axes[1, j].set_title(
                f"Table II, {noise_title(noise)}: median NN error per trial "
                "(dots), paper's median (bar)",
                fontsize=8.5,
            )
            axes[1, j].set_ylabel("arm lengths (log)", fontsize=8)
    fig.tight_layout()
    return fig


def figure_trial_values(samples: Sequence[ConditionSample], path: Path) -> str | None:
    """`plot_trial_values` written to `path` (PNG); its file name, or None without a figure."""
    return save_figure(plot_trial_values(samples), path)


def plot_discoveries(found: dict[str, list[dict]]) -> Figure | None:
    """found: {condition label: [per trial {event: iteration or None}]}, in order; one row per
    condition, the events of every trial on a log iteration axis, the paper's story as
    vertical lines (None without trials)."""
    if not any(found.values()):
        return None
    plt = pyplot()
    labels = [label for label, trials in found.items() if trials]
    fig, ax = plt.subplots(figsize=(8.5, 1.0 + 0.42 * len(labels)))
    y = np.arange(len(labels))[::-1]
    offsets = {e: k * 0.13 - 0.2 for k, e in enumerate((*EVENTS, INTEREST))}
    seen = set()
    for yi, label in zip(y, labels, strict=True):
        for trial in found[label]:
            for event, iteration in trial.items():
                if iteration is None:
                    continue
                ax.plot(
                    iteration,
                    yi + offsets[event],
                    EVENT_MARKERS[event],
                    ms=4,
                    color=EVENT_COLOURS[event],
                    mfc="none" if event != INTEREST else None,
                    label=None if event in seen else EVENT_LABELS[event],
                )
                seen.add(event)
    for event, iteration in PAPER_STORY.items():
        ax.axvline(
            iteration,
            color=EVENT_COLOURS[event],
            ls="--",
            lw=0.9,
            label=f"paper's story: {event}s near {iteration:,}",
        )
    ax.set_xscale("log")
    ax.set_yticks(y, labels, fontsize=7.5)
    ax.set_xlabel("iteration (log)", fontsize=8)
    ax.set_title("Discoveries per trial (each marker one trial)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return fig


def figure_discoveries(found: dict[str, list[dict]], path: Path) -> str | None:
    """`plot_discoveries` written to `path` (PNG); its file name, or None without a figure."""
    return save_figure(plot_discoveries(found), path)
