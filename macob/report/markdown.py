"""The prose of report.md, one function per section, each a list of lines.

`report_markdown(...)` joins them in the report's order: the study, what it shows (per
architecture, the central claim: `macob.report.findings`), Tables I and II, the paper's
comparisons and medians, the figures, the video, the run time and the files.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Sequence

import numpy as np

from macob.conditions import Study
from macob.evaluate import paper
from macob.report.discovery_order import Order, order_lines
from macob.report.findings import central_lines, fidelity_lines, paper_lines, picture_lines
from macob.report.results import ConditionResult
from macob.report.tables import fmt, md_table, noise_label
from macob.report.timeline import discovery_lines

CAPTIONS = {
    "fig3": "Fig. 3: end positions of magnetic1 (blue) and hookloop1 (green) at every "
    "iteration of one trial per architecture (the noise-free condition's first "
    "trial), in arm lengths; the squares are their rest positions, where they stay "
    "when a movement does not move them.",
    "fig4": "Fig. 4: interest of each module along the iterations, median over every trial "
    "of each active architecture with its Q1-Q3 band, one colour family per kind of "
    "module. The paper's story is hand, then sticks (near 10,000 iterations), then "
    "objects (near 20,000); when the stick modules pass the hand here, and when each "
    "trial first grasps a stick and moves an object: discoveries.png.",
    "ratios": "macob's medians over the paper's per condition, with their 95% "
    "cluster-bootstrap intervals over trials; the grey band is the tolerance "
    "(Table I +-25%, Table II a factor 1.5).",
    "trial_values": "Every trial's Table I cells (both spaces; dots) beside the paper's five "
    "numbers (box: Q1-Q3 and median, whiskers min-max), and every trial's "
    "median NN error beside the paper's median (bar); log axes.",
    "discoveries": "Per trial, the iteration of the first hand movement, the first stick "
    "grasp and the first object moved (the final positions away from rest), "
    "and for model babbling when a stick module's interest first exceeds the "
    "hand's; dashed: the paper's story (sticks near 10,000, objects near "
    "20,000 iterations).",
    "exploration": "Cells reached vs iterations (median and Q1-Q3 band over the trials and "
    "the two spaces) per architecture.",
    "competence": "Median competence error vs iterations (pooled; log axis), with the Q1-Q3 "
    "band of the per-trial medians.",
}


def study_lines(study: Study, conditions: list[ConditionResult]) -> list[str]:
    """The title, the description and what produced the report; how many trials it holds."""
    envs = sorted({c.env for c in study.conditions})
    dmps = sorted({c.dmp for c in study.conditions})
    trials = sorted({c.trials for c in study.conditions})
    iterations = sorted({c.iterations for c in study.conditions})
    done = sum(len(r.trials) for r in conditions)
    planned = sum(r.planned for r in conditions)
    e = study.evaluation

    def join(values: Iterable[object]) -> str:
        return ", ".join(f"{v:,}" if isinstance(v, int) else str(v) for v in values)

    versions: dict[str, set] = {}
    for t in (t for r in conditions for t in r.trials):
        for k, v in t.versions.items():
            versions.setdefault(k, set()).add(v)
    software = ", ".join(
        f"{k} {' / '.join(sorted(versions[k]))}"
        for k in ("macob", "python", "numpy", "scipy", "mujoco", "blas")
        if k in versions
    )
    lines = [f"# macob report: {study.name}", ""]
    if study.description:
        lines += [study.description, ""]
    lines += [
        f"Produced by the **{join(envs)}** environment, DMP variant **{join(dmps)}**, "
        f"**{join(trials)}** trials per condition of **{join(iterations)}** iterations, "
        f"{len(study.conditions)} conditions; competence on "
        + (
            f"the {e.goals:,}"
            if e.goals == paper.PAPER_GOALS
            else f"the first {e.goals:,} of the {paper.PAPER_GOALS:,}"
        )
        + f" shared goals ({', '.join(e.models)} exploitation, noise-free, "
        f"checkpoints at {', '.join(f'{f:.0%}' for f in e.checkpoints)} of the iterations).",
        "",
        f"Trials finished and evaluated: **{done} of {planned}**."
        + (f" Software of the trials: {software}." if software else ""),
    ]
    if done < planned:
        missing = [label for r in conditions for label in r.unfinished]
        more = f" and {len(missing) - 10} more" if len(missing) > 10 else ""
        lines.append(
            f"Missing (not yet finished or evaluated): {', '.join(missing[:10])}{more}. "
            "Run the same `macob sweep` command to complete them, then this report "
            "again."
        )
    if trials != [paper.PAPER_TRIALS] or iterations != [paper.PAPER_ITERATIONS]:
        lines += ["", paper_scale(iterations)]
    return lines + [""]


def paper_scale(iterations: Collection[int]) -> str:
    """What the paper's values are of, and what to expect of a study whose conditions have these
    iteration counts: shorter, longer, or as long with fewer trials."""
    if any(n < paper.PAPER_ITERATIONS for n in iterations):
        expect = "with fewer iterations expect fewer cells and larger errors."
    elif any(n > paper.PAPER_ITERATIONS for n in iterations):
        expect = "with more iterations expect more cells and smaller errors."
    else:
        expect = (
            "with fewer trials a median varies more from one study to the next (the exact "
            "replica, below, says how much)."
        )
    return (
        f"The paper's values are for {paper.PAPER_TRIALS} trials of "
        f"{paper.PAPER_ITERATIONS:,} iterations; {expect}"
    )


def table_i_lines(t1: list[dict]) -> list[str]:
    """Table I (`tables.table_i_rows`) beside the paper's values."""
    return [
        "## Table I: exploration of the spaces of interest",
        "",
        "Cells reached in magnetic1 and hookloop1 ([-2, 2]^d grid over their d-D spaces: 6-D "
        "in the 2-D scene, 9-D in the 3-D one; 10 bins per dimension), "
        "pooled over the two spaces and the trials; min, Q1, median, Q3, max truncated to "
        "integers; the median's 95% cluster-bootstrap interval over trials, truncated "
        "likewise. *paper*: "
        "Forestier & Oudeyer 2016, Table I.",
        "",
        md_table(
            [
                "architecture",
                "noise",
                "trials",
                "min",
                "Q1",
                "median",
                "Q3",
                "max",
                "median 95%",
                "paper min",
                "paper Q1",
                "paper median",
                "paper Q3",
                "paper max",
            ],
            [
                [
                    r["architecture"],
                    noise_label(r["noise"]),
                    r["trials"],
                    r["min"],
                    r["q1"],
                    r["median"],
                    r["q3"],
                    r["max"],
                    "–"
                    if r["median_ci_low"] is None
                    else f"{r['median_ci_low']:.0f}-{r['median_ci_high']:.0f}",
                    r["paper_min"],
                    r["paper_q1"],
                    r["paper_median"],
                    r["paper_q3"],
                    r["paper_max"],
                ]
                for r in t1
            ],
        ),
        "",
    ]


def table_ii_lines(t2: list[dict], models: Sequence[str]) -> list[str]:
    """Table II (`tables.table_ii_rows`, one row per condition and model) beside the paper's
    values, one column group per model."""
    header = ["architecture", "noise", "trials"]
    for m in models:
        header += [f"{m} exploitation", "95%", f"paper {m}"]
    rows = []
    for first in (r for r in t2 if r["model"] == models[0]):
        row = [first["architecture"], noise_label(first["noise"]), first["trials"]]
        for m in models:
            r = next(x for x in t2 if x["condition"] == first["condition"] and x["model"] == m)
            row += [
                r["median"],
                "–"
                if r["median_ci_low"] is None
                else f"{r['median_ci_low']:.3f}-{r['median_ci_high']:.3f}",
                r["paper"],
            ]
        rows.append(row)
    return [
        "## Table II: competence",
        "",
        "Median competence error (L2 distance between goal and reached final position, in "
        "the arm's units: the arm is 1.0 long) at the last checkpoint, pooled over the two "
        "spaces, the goals and the trials (from goal_errors.npz); executed in the "
        "noise-free environment; the median's 95% cluster-bootstrap interval over trials. "
        "*paper*: Table II.",
        "",
        md_table(header, rows),
        "",
    ]


def replay_lines(rows: list[dict]) -> list[str]:
    """The noisy conditions' NN errors split into coverage and replay (`tables.replay_rows`)."""
    if not rows:
        return []
    return [
        "### Table II with noise: coverage and replay (NN exploitation)",
        "",
        "For each goal the NN inverse picks the stored command whose stored outcome is "
        "nearest; the evaluation replays it once without noise (`macob.evaluate.replay`). "
        "*coverage*: median distance from the goal to that stored outcome (how near "
        "exploration came); *replay*: median distance from the stored outcome to where the "
        "noise-free replay lands (what a noisy database loses when replayed without "
        "noise); the error is at most their sum. Without noise the replay is 0 (up to "
        "rounding). Arm lengths, pooled over the trials, spaces and goals.",
        "",
        md_table(
            [
                "architecture",
                "noise",
                "trials",
                "NN error",
                "coverage",
                "replay",
                "goals with replay > coverage",
            ],
            [
                [
                    r["architecture"],
                    noise_label(r["noise"]),
                    r["trials"],
                    fmt(r["NN"], 3),
                    fmt(r["coverage"], 3),
                    fmt(r["replay"], 3),
                    "–" if r["replay_larger"] is None else f"{r['replay_larger']:.0%}",
                ]
                for r in rows
            ],
        ),
        "",
    ]


def figure_lines(figures: dict[str, str | None], competence: bool = True) -> list[str]:
    """The figures written ({key: file name or None}), each with its caption (CAPTIONS), and
    (if `competence`) a line where the competence curve is missing."""
    md = ["", "## Figures", ""]
    for key, name in figures.items():
        if name:
            md += [f"![{key}]({name})", "", CAPTIONS[key], ""]
    if competence and figures.get("competence") is None:
        md += [
            "No competence curve: the evaluation has a single checkpoint, whose values are "
            "Table II.",
            "",
        ]
    return md


def worker_time(seconds: float) -> str:
    """A total of worker seconds in hours (from one hour) or minutes."""
    if seconds >= 3600:
        return f"{seconds / 3600:.1f} worker-hours"
    return f"{seconds / 60:.1f} worker-minutes"


def runtime_lines(conditions: list[ConditionResult], history: list[dict]) -> list[str]:
    """The sweep runs that ran trials (sweep.json's "runs"), what the trials cost in all, and
    the median seconds per trial."""
    lines = []
    worked = [run for run in history if run["ran"]]
    trials = sum(len(result.trials) for result in conditions)
    if worked:
        lines = ["## Run time", "", "Sweep runs that ran trials (wall time):", ""]
        lines += [
            f"* {run['finished']}: {run['seconds']:.0f} s on {run['executor']} "
            f"({run['host']}), {run['ran']} trials run, {run['skipped']} skipped, "
            f"{run['failed']} failed"
            for run in worked
        ]
        recorded = sum(run["ran"] for run in worked)
        if recorded < trials:
            lines += [
                "",
                f"These runs finished {recorded} of the {trials} trials; the others "
                "finished in runs that were killed before they could record themselves "
                "(SIGKILL), or in `macob.explore` and `macob.evaluate` calls.",
            ]
        lines.append("")
    seconds = sum(t.seconds for result in conditions for t in result.trials)
    if seconds:
        lines = (lines or ["## Run time", ""]) + [
            f"The {trials} trials took {worker_time(seconds)} in all (every recorded "
            "run of their exploration and evaluation, each in one process).",
            "",
        ]
    rows = []
    for result in conditions:
        explore = [t.explore_seconds for t in result.trials if t.explore_seconds]
        evaluate = [t.evaluate_seconds for t in result.trials if t.evaluate_seconds]
        if explore or evaluate:
            rows.append(
                [
                    result.condition.name,
                    result.condition.env,
                    result.condition.iterations,
                    float(np.median(explore)) if explore else None,
                    float(np.median(evaluate)) if evaluate else None,
                ]
            )
    if not rows:
        return lines
    return (lines or ["## Run time", ""]) + [
        "Median seconds per trial, for trials explored in one go (resumed trials excluded).",
        "",
        md_table(
            ["condition", "env", "iterations", "explore s", "evaluate s"],
            [[r[0], r[1], r[2], fmt(r[3], 1), fmt(r[4], 1)] for r in rows],
        ),
        "",
    ]


def report_markdown(
    study: Study,
    conditions: list[ConditionResult],
    models: Sequence[str],
    *,
    t1: list[dict],
    t2: list[dict],
    fidelity: list[dict],
    central: list[dict],
    tests: list[dict],
    figures: dict[str, str | None],
    video_line: str,
    history: list[dict],
    files: Iterable[str],
    replay: Iterable[dict] = (),
    analysis: str | None = None,
    discoveries: Sequence[dict] = (),
    orders: Sequence[Order] = (),
) -> str:
    """The whole of report.md: what the study shows first (the per-architecture picture, the
    central claim), then Tables I and II, the paper's comparisons and medians, when the trials
    discovered the tools (`discoveries`: discoveries.csv's rows; `orders`: their tests,
    `macob.report.discovery_order`), the figures, the video, the
    run time and the file links.
    analysis: the name of a written analysis kept beside the report (linked first), or None."""
    md = study_lines(study, conditions)
    if analysis:
        md += [
            f"A written analysis of these results, kept beside this report (not generated): "
            f"[{analysis}]({analysis}).",
            "",
        ]
    short = any(c.iterations < paper.PAPER_ITERATIONS for c in study.conditions)
    md += picture_lines(t1, t2, short) + central_lines(central)
    md += table_i_lines(t1) + table_ii_lines(t2, models) + replay_lines(list(replay))
    md += paper_lines(study, tests) + fidelity_lines(fidelity) + discovery_lines(discoveries)
    md += order_lines(orders)
    md += figure_lines(figures)
    md += ["## Video", "", video_line, ""]
    md += runtime_lines(conditions, history)
    md += ["## Files", "", ", ".join(f"[{name}]({name})" for name in files), ""]
    return "\n".join(md)


def statistics_markdown(
    study: Study, parts: dict, figures: dict[str, str | None], goal_errors: bool
) -> str:
    """statistics.md of a committed report (`write.write_committed_statistics`): the
    per-architecture picture, the central claim, Table I, the paper's comparisons and medians,
    recomputed from the committed trials.csv (and goal_errors.npz)."""
    source = "trials.csv and goal_errors.npz" if goal_errors else "trials.csv"
    source_file = study.source
    where = source_file.parent.name if source_file else ""
    conditions = (
        f"{where}/{source_file.name}"
        if source_file and where == "experiments"
        else getattr(source_file, "name", "CONDITIONS")
    )
    md = [
        f"# macob statistics: {study.name}",
        "",
        f"Recomputed from this directory's committed {source} alone (`macob report DIR "
        f"--committed {conditions}`), with the trial as the unit. Where report.md was "
        "written by older code, these supersede its statistics sections; where it was "
        "written by today's, they are its own.",
    ]
    if not goal_errors:
        md += [
            "",
            "**Not recomputable**: this study's per-goal competence errors were not "
            "committed (no goal_errors.npz, and its trial directories are not kept). Its "
            "Table II medians in table2.csv and report.md, pooled over trials, spaces and "
            "goals, and every pooled Table II p-value cannot be checked by anyone, and have "
            "no interval. What trials.csv gives instead: each trial's median error, so the "
            "Table II tests with the trial as the unit below, and the median of the trial "
            "medians with its interval (table2's `trial_median`).",
        ]
    md += [""]
    t1, t2 = parts["t1"], parts["t2"]
    md += picture_lines(t1, t2) + central_lines(parts["central"]) + table_i_lines(t1)
    md += trial_median_lines(t2)
    md += paper_lines(study, parts["tests"]) + fidelity_lines(parts["fidelity"])
    return "\n".join(md + figure_lines(figures, competence=False))


def trial_median_lines(t2: list[dict]) -> list[str]:
    """The median of each condition's per-trial median errors, with its interval over trials."""
    models = list(dict.fromkeys(r["model"] for r in t2))
    header = ["architecture", "noise", "trials"]
    for m in models:
        header += [f"{m}: median of trial medians", "95%", f"paper {m} (pooled)"]
    rows = []
    for first in (r for r in t2 if r["model"] == models[0]):
        row = [first["architecture"], noise_label(first["noise"]), first["trials"]]
        for m in models:
            r = next(x for x in t2 if x["condition"] == first["condition"] and x["model"] == m)
            row += [
                r["trial_median"],
                "–"
                if r["trial_median_ci_low"] is None
                else f"{r['trial_median_ci_low']:.3f}-{r['trial_median_ci_high']:.3f}",
                r["paper"],
            ]
        rows.append(row)
    return [
        "## Table II from the trials",
        "",
        "Per condition, the median over its trials of each trial's median competence error "
        "(arm lengths, last checkpoint), with its 95% bootstrap interval over trials; the "
        "paper's value is its pooled median.",
        "",
        md_table(header, rows),
        "",
    ]
