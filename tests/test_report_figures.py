"""The report's figures as matplotlib objects (panels, titles, labels, legends, colours)."""

from __future__ import annotations

import colorsys

import matplotlib
import numpy as np
import pytest

from macob import report
from macob.exploration.store import TrialStore
from macob.report import evidence, write
from macob.report.committed import load_samples
from macob.sweep import sweep

matplotlib.use("Agg")

STUDY = """
[study]
name = "figures-test"
env = "reference"
trials = 2
iterations = 300
checkpoint_every = 300

[evaluation]
goals = 5
models = ["NN", "LWLR"]
checkpoints = [0.0, 1.0]

[grid]
architectures = ["F-NN-RGB", "M-NN-AMB", "M-NN-RMB"]
noise = [0.0, 0.1]
"""
ARCHS = ["F-NN-RGB", "M-NN-AMB", "M-NN-RMB"]  # the conditions' order (Fig. 3's panels)
LEGEND = ["F-NN-RGB", "M-NN-RMB", "M-NN-AMB"]  # report.ARCH_STYLES's order


@pytest.fixture(scope="module")
def conditions(tmp_path_factory):
    root = tmp_path_factory.mktemp("figures")
    (root / "study.toml").write_text(STUDY)
    sweep(root / "study.toml", root / "out", workers=1, progress=False)
    return report.collect(root / "out")


@pytest.fixture
def plt():
    import matplotlib.pyplot as plt

    yield plt
    plt.close("all")


def hue_distance(a: float, b: float) -> float:
    """Distance of two hues on the colour circle, in [0, 0.5]."""
    return min(abs(a - b), 1 - abs(a - b))


def visible_axes(fig):
    return [ax for ax in fig.axes if ax.axison]


def test_fig3_panels_titles_labels_and_legend(conditions, plt):
    _, results = conditions
    fig = report.plot_end_positions(results)
    axes = visible_axes(fig)
    assert [ax.get_title() for ax in axes] == [f"{arch}, trial 0" for arch in ARCHS]
    for ax in axes:
        assert ax.get_xlabel() == "x (arm lengths)" and ax.get_ylabel() == "y (arm lengths)"
        assert ax.get_xlim() == ax.get_ylim() == (-1.6, 1.6)
        points = [c for c in ax.collections if c.get_label().endswith("after a movement")]
        assert len(points) == 2 and all(c.get_sizes()[0] >= 9 for c in points)
        assert ax.texts[0].get_text().startswith("times moved: magnetic1 ")
    (legend,) = fig.legends
    labels = [t.get_text() for t in legend.get_texts()]
    assert labels == [
        "the hand's reach",
        "arm base",
        "sticks at rest",
        "magnetic1: end position after a movement",
        "magnetic1 at rest (where it stays when not moved)",
        "hookloop1: end position after a movement",
        "hookloop1 at rest (where it stays when not moved)",
    ]
    rest = [c for c in axes[0].collections if "at rest" in c.get_label()]
    assert [tuple(c.get_offsets()[0]) for c in rest] == [(-0.3, 1.1), (0.3, 1.1)]


def test_fig4_one_colour_family_per_kind_and_every_module_in_the_legend(conditions, plt):
    _, results = conditions
    fig = report.plot_interests(results)
    axes = visible_axes(fig)
    assert [ax.get_title() for ax in axes] == [
        "M-NN-AMB, no stick noise: median over 2 trials, Q1-Q3 band",
        "M-NN-AMB, stick noise 0.1: median over 2 trials, Q1-Q3 band",
    ]
    ax = axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(labels) == 15 and len(ax.lines) == 15
    names = [label.split(" (always 0)")[0] for label in labels]
    assert names[:3] == ["hand", "magnetic stick (stick1)", "hook-and-loop stick (stick2)"]
    assert names[3:] == [
        "magnetic1",
        "magnetic2",
        "magnetic3",
        "hookloop1",
        "hookloop2",
        "hookloop3",
        "cat",
        "dog",
        "static1",
        "static2",
        "static3",
        "static4",
    ]
    families = {
        "hand": [0],
        "stick": [1, 2],
        "magnetic": [3, 4, 5],
        "hookloop": [6, 7, 8],
        "animal": [9, 10],
        "static": [11, 12, 13, 14],
    }
    hsv = [colorsys.rgb_to_hsv(*matplotlib.colors.to_rgb(line.get_color())) for line in ax.lines]
    hues = {}
    for family, members in families.items():
        if family == "static":
            assert all(hsv[i][1] < 0.05 for i in members)  # greys
            continue
        assert all(hsv[i][1] > 0.25 for i in members), family
        member_hues = [hsv[i][0] for i in members]
        assert max(hue_distance(member_hues[0], h) for h in member_hues) < 0.08, family
        hues[family] = member_hues[0]
    apart = [
        hue_distance(a, b)
        for i, a in enumerate(hues.values())
        for b in list(hues.values())[i + 1 :]
    ]
    assert min(apart) > 0.03  # families apart
    assert len({line.get_color() for line in ax.lines}) == 15
    # the hand's line is the median over the trials of their stored interests
    amb = next(r for r in results if r.condition.arch == "M-NN-AMB" and r.condition.noise == 0)
    stored = np.stack([TrialStore(t.path).load(("interest",))["interest"] for t in amb.trials])
    x, y = ax.lines[0].get_data()
    assert np.array_equal(y, np.median(stored[:, np.asarray(x) - 1, 0], axis=0))


def test_paper_ratios_forest_has_a_row_per_condition_and_its_interval(conditions, plt):
    _, results = conditions
    t1 = [
        {
            "condition": r.condition.name,
            "architecture": r.condition.arch,
            "noise": r.condition.noise,
            "ratio": 1.1,
            "ratio_ci_low": 0.9,
            "ratio_ci_high": 1.3,
        }
        for r in results
    ]
    t2 = [
        {
            **row,
            "model": m,
            "ratio_ci_low": None if m == "LWLR" else 0.8,
            "ratio_ci_high": None if m == "LWLR" else 1.2,
        }
        for row in t1
        for m in ("NN", "LWLR")
    ]
    fig = evidence.plot_paper_ratios(t1, t2, ("NN", "LWLR"))
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == [
        "Table I: cells",
        "Table II: NN error",
        "Table II: LWLR error",
    ]
    labels = [t.get_text() for t in axes[0].get_yticklabels()]
    assert labels == [
        f"{r.condition.arch} ({'No' if r.condition.noise == 0 else 'Yes'})" for r in results
    ]
    intervals = [
        line.get_xdata()
        for line in axes[0].lines
        if len(line.get_xdata()) == 2 and line.get_xdata()[0] != line.get_xdata()[1]
    ]
    assert len(intervals) == len(results) and all(list(i) == [0.9, 1.3] for i in intervals)
    assert "hollow: no interval" in fig._suptitle.get_text()  # LWLR has none
    assert evidence.plot_paper_ratios([], [], ("NN",)) is None


def test_trial_values_show_every_trial_beside_the_papers_numbers(conditions, plt, tmp_path):
    study, results = conditions
    models = study.evaluation.models
    (tmp_path / "trials.csv").write_text(report.to_csv(report.trial_rows(results, models)))
    samples = load_samples(tmp_path, list(study.conditions), models)
    fig = evidence.plot_trial_values(samples)
    axes = fig.axes
    assert len(axes) == 4  # Table I and II x two noise levels
    dots = axes[0].collections[0].get_offsets()
    first = next(s for s in samples if s.condition.noise == 0)
    assert len(dots) == 2 * first.trials  # both spaces of every trial
    assert axes[0].get_yscale() == "log" and "paper (box)" in axes[0].get_title()


def test_discoveries_one_row_per_condition_and_the_papers_story(conditions, plt):
    _, results = conditions
    found = write.discoveries(write.discovery_rows(results))
    assert list(found) == [
        f"{r.condition.arch} ({'No' if r.condition.noise == 0 else 'Yes'})" for r in results
    ]
    fig = evidence.plot_discoveries(found)
    (ax,) = visible_axes(fig)
    assert [t.get_text() for t in ax.get_yticklabels()] == list(found)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "paper's story: sticks near 10,000" in legend and "first stick grasp" in legend
    assert ax.get_xscale() == "log"


def test_exploration_panels_share_their_y_axis(conditions, plt):
    _, results = conditions
    fig = report.plot_exploration(results)
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == [
        "Exploration, no stick noise",
        "Exploration, stick noise 0.1",
    ]
    assert axes[0].get_shared_y_axes().joined(axes[0], axes[1])
    assert axes[0].get_ylabel() == "cells reached (magnetic1, hookloop1)"
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == LEGEND


def test_competence_panels_share_one_y_axis(conditions, plt):
    study, results = conditions
    rows = report.competence_curve_rows(results, study.evaluation.models)
    fig = report.plot_competence(rows, results, study.evaluation.models)
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == [
        "NN exploitation, no stick noise",
        "NN exploitation, stick noise 0.1",
        "LWLR exploitation, no stick noise",
        "LWLR exploitation, stick noise 0.1",
    ]
    assert all(axes[0].get_shared_y_axes().joined(axes[0], ax) for ax in axes[1:])
    assert axes[0].get_ylabel() == axes[2].get_ylabel() == "median error (arm lengths, log)"
    assert {ax.get_yscale() for ax in axes} == {"log"}
    assert [t.get_text() for t in fig.legends[0].get_texts()] == LEGEND


def test_figures_are_written(conditions, tmp_path):
    study, results = conditions
    rows = report.competence_curve_rows(results, study.evaluation.models)
    names = [
        report.figure_end_positions(results, tmp_path / "a.png"),
        report.figure_interests(results, tmp_path / "b.png"),
        report.figure_exploration(results, tmp_path / "c.png"),
        report.figure_competence(rows, results, study.evaluation.models, tmp_path / "d.png"),
    ]
    assert names == ["a.png", "b.png", "c.png", "d.png"]
    assert all((tmp_path / n).read_bytes()[:4] == b"\x89PNG" for n in names)
    assert report.plot_end_positions([]) is None and report.plot_interests([]) is None
