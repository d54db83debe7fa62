"""The report of a sweep: the paper's Tables I and II with statistics, figures and a video.

`write_report(dir)` reads a sweep directory (`macob.sweep`) and writes, next to each other:

    report.md                 what the study shows, the tables (with the paper's values), the
                              tests, the figures
    trials.csv                per trial: seed, cells per space, median error per model
    goal_errors.npz           per trial, model, space and goal: the error at the last checkpoint
    table1.csv                cells reached: min, Q1, median, Q3, max per condition, + paper,
                              the median's and the ratio's 95% intervals over trials
    table2.csv                median competence error per condition and model, + paper, ratio,
                              intervals (recomputed from goal_errors.npz)
    fidelity.csv              the medians over the paper's, within the tolerances?
    mannwhitney.csv           the central claim and the paper's comparisons, one row per pair:
                              the trial-level exact test first, the pooled test beside it
    exploration_curves.csv    cells vs iterations per condition: median, Q1, Q3
    competence_curves.csv     median error vs iterations per condition and model
    discoveries.csv           per trial: the iteration of its first hand movement, stick
                              grasp, object moved (and stick interest over the hand's)
    discovery_order.csv       whether each active architecture gets there earlier or later
                              than each other one, exact tests with Holm (with an AMB only)
    fig3_end_positions.png    end positions of magnetic1 and hookloop1 over one trial per arch
    fig4_interests.png        interest of every module vs iterations, median over AMB trials
    exploration.png           cells vs iterations per architecture, quartile bands
    competence.png            median competence error vs iterations (log axis)
    paper_ratios.png          forest plot of the medians over the paper's, with intervals
    trial_values.png          every trial's values beside the paper's five numbers
    discoveries.png           per trial: first hand movement, stick grasp, object moved
    tool_use.mp4              a captioned montage of the first tool and object discoveries

Cells are counted on the [-2, 2]^d grid with 10 bins, pooled over the two spaces and the
trials, printed truncated (int()); Table II pools the errors of both spaces and all goals of all
trials at the last checkpoint. Every table and test is computed from the committed trials.csv
and goal_errors.npz (`macob.report.committed`), the trial as the unit. Only trials that are
finished and evaluated count; the report says how many that is.

The package, in the order it is used: `results` (the sweep's trials, read through `TrialStore`),
`tables` (rows, CSV, markdown tables), `figures` (matplotlib), `montage` and `video` (the
tool-use video, re-executing movements), `markdown` (the prose of report.md), `write` (all of it
into the sweep directory).
"""

from macob.report.figures import (
    ARCH_STYLES,
    FAMILY_COLOURS,
    OBJECT_COLOURS,
    UNITS,
    figure_competence,
    figure_end_positions,
    figure_exploration,
    figure_interests,
    module_colours,
    plot_competence,
    plot_end_positions,
    plot_exploration,
    plot_interests,
)
from macob.report.results import ConditionResult, TrialResult, collect
from macob.report.tables import (
    competence_curve_rows,
    exploration_curve_rows,
    fidelity_rows,
    noise_label,
    noise_title,
    replay_rows,
    table_i_rows,
    table_ii_rows,
    to_csv,
    trial_rows,
)
from macob.report.video import VIDEO, render_tool_use
from macob.report.write import main_summary, write_committed_statistics, write_report

__all__ = [
    "ARCH_STYLES",
    "FAMILY_COLOURS",
    "OBJECT_COLOURS",
    "UNITS",
    "VIDEO",
    "ConditionResult",
    "TrialResult",
    "collect",
    "competence_curve_rows",
    "exploration_curve_rows",
    "fidelity_rows",
    "figure_competence",
    "figure_end_positions",
    "figure_exploration",
    "figure_interests",
    "main_summary",
    "module_colours",
    "noise_label",
    "noise_title",
    "plot_competence",
    "plot_end_positions",
    "plot_exploration",
    "plot_interests",
    "render_tool_use",
    "replay_rows",
    "table_i_rows",
    "table_ii_rows",
    "to_csv",
    "trial_rows",
    "write_committed_statistics",
    "write_report",
]
