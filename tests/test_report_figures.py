"""The report's figures as matplotlib objects (panels, titles, labels, legends, colours)."""

from __future__ import annotations

import colorsys

import matplotlib
import pytest

from macob import report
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
ARCHS = ["F-NN-RGB", "M-NN-AMB", "M-NN-RMB"]      # the conditions' order (Fig. 3's panels)
LEGEND = ["F-NN-RGB", "M-NN-RMB", "M-NN-AMB"]     # report.ARCH_STYLES's order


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
    assert labels == ["the hand's reach", "arm base", "sticks at rest",
                      "magnetic1: end position after a movement",
                      "magnetic1 at rest (where it stays when not moved)",
                      "hookloop1: end position after a movement",
                      "hookloop1 at rest (where it stays when not moved)"]
    rest = [c for c in axes[0].collections if "at rest" in c.get_label()]
    assert [tuple(c.get_offsets()[0]) for c in rest] == [(-0.3, 1.1), (0.3, 1.1)]


def test_fig4_one_colour_family_per_kind_and_every_module_in_the_legend(conditions, plt):
    _, results = conditions
    fig = report.plot_interests(results)
    (ax,) = fig.axes
    assert ax.get_title() == "Fig. 4: interest of each module, M-NN-AMB, no stick noise, trial 0"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(labels) == 15 and len(ax.lines) == 15
    names = [label.split(" (always 0)")[0] for label in labels]
    assert names[:3] == ["hand", "magnetic stick (stick1)", "hook-and-loop stick (stick2)"]
    assert names[3:] == ["magnetic1", "magnetic2", "magnetic3", "hookloop1", "hookloop2",
                         "hookloop3", "cat", "dog", "static1", "static2", "static3", "static4"]
    families = {"hand": [0], "stick": [1, 2], "magnetic": [3, 4, 5], "hookloop": [6, 7, 8],
                "animal": [9, 10], "static": [11, 12, 13, 14]}
    hsv = [colorsys.rgb_to_hsv(*matplotlib.colors.to_rgb(line.get_color())) for line in ax.lines]
    hues = {}
    for family, members in families.items():
        if family == "static":
            assert all(hsv[i][1] < 0.05 for i in members)           # greys
            continue
        assert all(hsv[i][1] > 0.25 for i in members), family
        member_hues = [hsv[i][0] for i in members]
        assert max(hue_distance(member_hues[0], h) for h in member_hues) < 0.08, family
        hues[family] = member_hues[0]
    apart = [hue_distance(a, b) for i, a in enumerate(hues.values())
             for b in list(hues.values())[i + 1:]]
    assert min(apart) > 0.03                                          # families apart
    assert len({line.get_color() for line in ax.lines}) == 15


def test_exploration_panels_share_their_y_axis(conditions, plt):
    _, results = conditions
    fig = report.plot_exploration(results)
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["Exploration, no stick noise",
                                               "Exploration, stick noise 0.1"]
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
        "NN exploitation, no stick noise", "NN exploitation, stick noise 0.1",
        "LWLR exploitation, no stick noise", "LWLR exploitation, stick noise 0.1"]
    assert all(axes[0].get_shared_y_axes().joined(axes[0], ax) for ax in axes[1:])
    assert axes[0].get_ylabel() == axes[2].get_ylabel() == "median error (arm lengths)"
    assert [t.get_text() for t in fig.legends[0].get_texts()] == LEGEND


def test_figures_are_written(conditions, tmp_path):
    study, results = conditions
    rows = report.competence_curve_rows(results, study.evaluation.models)
    names = [report.figure_end_positions(results, tmp_path / "a.png"),
             report.figure_interests(results, tmp_path / "b.png"),
             report.figure_exploration(results, tmp_path / "c.png"),
             report.figure_competence(rows, results, study.evaluation.models,
                                      tmp_path / "d.png")]
    assert names == ["a.png", "b.png", "c.png", "d.png"]
    assert all((tmp_path / n).read_bytes()[:4] == b"\x89PNG" for n in names)
    assert report.plot_end_positions([]) is None and report.plot_interests([]) is None
