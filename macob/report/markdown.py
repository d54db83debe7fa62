"""The prose of report.md, one function per section, each a list of lines.

`report_markdown(...)` joins them in the report's order: the study, Table I, Table II, how
close their medians are to the paper's, the statistics, the figures, the video, the run time
and the files.
"""

from __future__ import annotations

import numpy as np

from macob.conditions import Study
from macob.evaluate import paper
from macob.evaluate.claims import LENGTH_NOTE, UNTESTABLE, passing_p, reproduces, summarise
from macob.evaluate.stats import format_p
from macob.report.results import ConditionResult
from macob.report.tables import (
    TABLE_I_TOLERANCE,
    TABLE_II_FACTOR,
    fmt,
    md_table,
    noise_label,
)

CAPTIONS = {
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


def study_lines(study: Study, conditions: list[ConditionResult]) -> list[str]:
    """The title, the description and what produced the report; how many trials it holds."""
    envs = sorted({c.env for c in study.conditions})
    dmps = sorted({c.dmp for c in study.conditions})
    trials = sorted({c.trials for c in study.conditions})
    iterations = sorted({c.iterations for c in study.conditions})
    done = sum(len(r.trials) for r in conditions)
    planned = sum(r.planned for r in conditions)
    e = study.evaluation

    def join(values):
        return ", ".join(f"{v:,}" if isinstance(v, int) else str(v) for v in values)

    versions: dict[str, set] = {}
    for t in (t for r in conditions for t in r.trials):
        for k, v in t.versions.items():
            versions.setdefault(k, set()).add(v)
    software = ", ".join(f"{k} {' / '.join(sorted(versions[k]))}"
                         for k in ("macob", "python", "numpy", "scipy", "mujoco") if k in versions)
    lines = [f"# macob report: {study.name}", ""]
    if study.description:
        lines += [study.description, ""]
    lines += [
        f"Produced by the **{join(envs)}** environment, DMP variant **{join(dmps)}**, "
        f"**{join(trials)}** trials per condition of **{join(iterations)}** iterations, "
        f"{len(study.conditions)} conditions; competence on "
        + (f"the {e.goals:,}" if e.goals == paper.PAPER_GOALS else
           f"the first {e.goals:,} of the {paper.PAPER_GOALS:,}")
        + f" shared goals ({', '.join(e.models)} exploitation, noise-free, "
        f"checkpoints at {', '.join(f'{f:.0%}' for f in e.checkpoints)} of the iterations).",
        "",
        f"Trials finished and evaluated: **{done} of {planned}**."
        + (f" Software of the trials: {software}." if software else "")]
    if done < planned:
        missing = [label for r in conditions for label in r.unfinished]
        more = f" and {len(missing) - 10} more" if len(missing) > 10 else ""
        lines.append(f"Missing (not yet finished or evaluated): {', '.join(missing[:10])}{more}. "
                     "Run the same `macob sweep` command to complete them, then this report "
                     "again.")
    if trials != [paper.PAPER_TRIALS] or iterations != [paper.PAPER_ITERATIONS]:
        lines += ["", paper_scale(iterations)]
    return lines + [""]


def paper_scale(iterations) -> str:
    """What the paper's values are of, and what to expect of a study whose conditions have these
    iteration counts: shorter, longer, or as long with fewer trials."""
    if any(n < paper.PAPER_ITERATIONS for n in iterations):
        expect = "with fewer iterations expect fewer cells and larger errors."
    elif any(n > paper.PAPER_ITERATIONS for n in iterations):
        expect = "with more iterations expect more cells and smaller errors."
    else:
        expect = ("with fewer trials a median varies more from one study to the next (the exact "
                  "replica, below, says how much).")
    return (f"The paper's values are for {paper.PAPER_TRIALS} trials of "
            f"{paper.PAPER_ITERATIONS:,} iterations; {expect}")


def table_i_lines(t1: list[dict]) -> list[str]:
    """Table I (`tables.table_i_rows`) beside the paper's values."""
    return ["## Table I: exploration of the spaces of interest", "",
            "Cells reached in magnetic1 and hookloop1 ([-2, 2]^d grid over their d-D spaces: 6-D "
            "in the 2-D scene, 9-D in the 3-D one; 10 bins per dimension), "
            "pooled over the two spaces and the trials; min, Q1, median, Q3, max truncated to "
            "integers. *paper*: Forestier & Oudeyer 2016, Table I.", "",
            md_table(
                ["architecture", "noise", "trials", "min", "Q1", "median", "Q3", "max",
                 "paper min", "paper Q1", "paper median", "paper Q3", "paper max"],
                [[r["architecture"], noise_label(r["noise"]), r["trials"], r["min"], r["q1"],
                  r["median"], r["q3"], r["max"], r["paper_min"], r["paper_q1"],
                  r["paper_median"], r["paper_q3"], r["paper_max"]] for r in t1]),
            ""]


def table_ii_lines(t2: list[dict], models) -> list[str]:
    """Table II (`tables.table_ii_rows`) beside the paper's values."""
    header = ["architecture", "noise", "trials"]
    for m in models:
        header += [f"{m} exploitation", f"paper {m}"]
    return ["## Table II: competence", "",
            "Median competence error (L2 distance between goal and reached final position, in "
            "the arm's units: the arm is 1.0 long) at the last checkpoint, pooled over the two "
            "spaces, the goals and the trials; executed in the noise-free environment. "
            "*paper*: Table II.", "",
            md_table(header, [
                [r["architecture"], noise_label(r["noise"]), r["trials"]]
                + [v for m in models for v in (r[m], r[f"paper_{m}"])] for r in t2]),
            ""]


def replay_lines(rows: list[dict]) -> list[str]:
    """The noisy conditions' NN errors split into coverage and replay (`tables.replay_rows`)."""
    if not rows:
        return []
    return ["### Table II with noise: coverage and replay (NN exploitation)", "",
            "For each goal the NN inverse picks the stored command whose stored outcome is "
            "nearest; the evaluation replays it once without noise (`macob.evaluate.replay`). "
            "*coverage*: median distance from the goal to that stored outcome (how near "
            "exploration came); *replay*: median distance from the stored outcome to where the "
            "noise-free replay lands (what a noisy database loses when replayed without "
            "noise); the error is at most their sum. Without noise the replay is 0 (up to "
            "rounding). Arm lengths, pooled over the trials, spaces and goals.", "",
            md_table(["architecture", "noise", "trials", "NN error", "coverage", "replay",
                      "goals with replay > coverage"],
                     [[r["architecture"], noise_label(r["noise"]), r["trials"], fmt(r["NN"], 3),
                       fmt(r["coverage"], 3), fmt(r["replay"], 3),
                       "–" if r["replay_larger"] is None else f"{r['replay_larger']:.0%}"]
                      for r in rows]), ""]


def needed(row: dict) -> str:
    """A row's bound, and what this study needs instead where that differs (`passing_p`)."""
    asked = passing_p(row["threshold"], row["smallest_p"], row["threshold_at_n"])
    if asked == row["threshold"]:
        return f"< {row['threshold']:g}"
    return f"< {row['threshold']:g} (< {format_p(asked)} at this n)"


def claims_lines(study: Study, central: list[dict], tests: list[dict]) -> list[str]:
    """The statistics section: the central claim, then the paper's comparisons, each with its
    verdict at this study's n."""
    short = any(c.iterations < paper.PAPER_ITERATIONS for c in study.conditions)
    header = ["table", "claim", "noise", "model", "pairs", "weakest pair: p", "smallest p at "
              "this n", "needed", "reproduces", "trials as units: largest p",
              "exact replica: every pair passes"]

    def table(rows):
        return md_table(header, [
            [g.table, g.claim, g.noise, g.model or "–", g.pairs,
             f"{format_p(g.weakest['p'])} ({g.weakest['lower']} vs {g.weakest['higher']})",
             format_p(g.weakest["smallest_p"]), needed(g.weakest),
             g.at_this_length, g.trials_p,
             "–" if g.replica_every is None else f"{g.replica_every:.0%}"]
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
          "no data can give less. *needed*: the claim's bound, and in brackets what this "
          "study needs instead where that differs: where even the smallest p is above the "
          "bound (the paper's bounds came from 200 values per condition for Table I, 200,000 "
          "for Table II), p < 0.05, the direction; where the bound is within reach but the "
          "paper had more values, the bound carried to this n, the p-value that the weakest "
          "effect the bound allows gives with these sizes (`macob.evaluate.stats.p_at_n`, at "
          "most 0.05). *reproduces*: **yes** when p is below the bound; **yes at this n** when "
          "it is below what this study needs; **untestable at this n** when even the smallest "
          "p is 0.05 or more (too few values, whatever they are); **no** otherwise. "
          "*exact replica*: for a Table I claim at the paper's length, the share of replica "
          "studies, drawing as many values of each condition from the paper's own Table I "
          "distribution (`macob.evaluate.replica`), that pass every pair of the claim as "
          "the verdict counts it: below that share of 100%, the paper's own data would miss the "
          "claim at this n that often (the values drawn independently; a real study's two "
          "spaces of one trial are not, so it passes somewhat less often). "
          "Every pair with its U, p and replica share: mannwhitney.csv.", "",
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
    done = sum(reproduces(r) for r in tests)
    untestable = sum(r["verdict"] == UNTESTABLE for r in tests)
    md += ["", f"{done} of {len(tests)} pairwise comparisons reproduce at this n"
           + (f"; {untestable} are {UNTESTABLE} (too few values for p < 0.05 even when every "
              "value of one condition is above every value of the other)." if untestable
              else ".")]
    if short:
        md += ["", LENGTH_NOTE]
    return md + [""]


def fidelity_lines(fidelity: list[dict]) -> list[str]:
    """How close the medians are to the paper's (`tables.fidelity_rows`), with the counts, and
    what an exact replica of the paper would give with as many values."""
    def mark(ratio, within):
        return "–" if ratio is None else f"{ratio:.2f} ({'yes' if within else 'no'})"

    def replica(r):
        if r.get("replica_within") is None:
            return "–"
        inside = "inside" if r["in_replica_range"] else "**outside**"
        return (f"{r['replica_within']:.0%}; {r['replica_low']:.0f}-{r['replica_high']:.0f} "
                f"({inside})")

    cells = [r["cells_within"] for r in fidelity if r["cells_within"] is not None]
    errors = [r["nn_error_within"] for r in fidelity if r["nn_error_within"] is not None]
    replicas = [r for r in fidelity if r.get("replica_within") is not None]
    expected = sum(r["replica_within"] for r in replicas)
    outside = [f"{r['architecture']} ({noise_label(r['noise'])})" for r in replicas
               if not r["in_replica_range"]]
    md = ["## Against the paper's medians", "",
          f"macob's median over the paper's: Table I cells (within +-{TABLE_I_TOLERANCE:.0%}: "
          f"**{sum(cells)} of {len(cells)}** conditions) and Table II NN-exploitation error "
          f"(within a factor {TABLE_II_FACTOR:g}: **{sum(errors)} of {len(errors)}**). "
          + paper_scale([r["iterations"] for r in fidelity]), ""]
    if replicas:
        md += [f"*Exact replica*: a study drawing as many Table I values (2 spaces x the trials) "
               "from the paper's own distribution (its five numbers, log-linear between them: "
               "`macob.evaluate.replica`; the values drawn independently, where a trial's "
               "two spaces are not, so a real study spreads somewhat more) has its median "
               f"within +-{TABLE_I_TOLERANCE:.0%} of the paper's this often, and 90% of the "
               f"time between these two values. Such a replica would have **{expected:.1f} of "
               f"{len(replicas)}** medians within +-{TABLE_I_TOLERANCE:.0%} on average; "
               + (f"macob's median is outside the replica's 90% range for "
                  f"{', '.join(outside)}." if outside else
                  "macob's median is inside the replica's 90% range for every condition."), ""]
    return md + [md_table(["architecture", "noise", "trials", "Table I cells / paper",
                           "exact replica: within, 90% range", "Table II NN error / paper"],
                          [[r["architecture"], noise_label(r["noise"]), r["trials"],
                            mark(r["cells_ratio"], r["cells_within"]), replica(r),
                            mark(r["nn_error_ratio"], r["nn_error_within"])] for r in fidelity]),
                 ""]


def figure_lines(figures: dict[str, str | None]) -> list[str]:
    """The figures written ({key: file name or None}), each with its caption (CAPTIONS)."""
    md = ["", "## Figures", ""]
    for key, name in figures.items():
        if name:
            md += [f"![{key}]({name})", "", CAPTIONS[key], ""]
    if figures.get("competence") is None:
        md += ["No competence curve: the evaluation has a single checkpoint, whose values are "
               "Table II.", ""]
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
        lines += [f"* {run['finished']}: {run['seconds']:.0f} s on {run['executor']} "
                  f"({run['host']}), {run['ran']} trials run, {run['skipped']} skipped, "
                  f"{run['failed']} failed" for run in worked]
        recorded = sum(run["ran"] for run in worked)
        if recorded < trials:
            lines += ["", f"These runs finished {recorded} of the {trials} trials; the others "
                      "finished in runs that were killed before they could record themselves "
                      "(SIGKILL), or in `macob.explore` and `macob.evaluate` calls."]
        lines.append("")
    seconds = sum(t.seconds for result in conditions for t in result.trials)
    if seconds:
        lines = (lines or ["## Run time", ""]) + [
            f"The {trials} trials took {worker_time(seconds)} in all (every recorded "
            "run of their exploration and evaluation, each in one process).", ""]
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
            "", md_table(["condition", "env", "iterations", "explore s", "evaluate s"],
                         [[r[0], r[1], r[2], fmt(r[3], 1), fmt(r[4], 1)] for r in rows]),
            ""]


def report_markdown(study: Study, conditions: list[ConditionResult], models, *, t1, t2,
                    fidelity, central, tests, figures, video_line: str,
                    history: list[dict], files, replay=(), analysis: str | None = None) -> str:
    """The whole of report.md: the sections above, then the video line and the file links.
    analysis: the name of a written analysis kept beside the report (linked first), or None."""
    md = study_lines(study, conditions)
    if analysis:
        md += [f"A written analysis of these results, kept beside this report (not generated): "
               f"[{analysis}]({analysis}).", ""]
    md += table_i_lines(t1) + table_ii_lines(t2, models) + replay_lines(list(replay))
    md += fidelity_lines(fidelity)
    md += claims_lines(study, central, tests)
    md += figure_lines(figures)
    md += ["## Video", "", video_line, ""]
    md += runtime_lines(conditions, history)
    md += ["## Files", "", ", ".join(f"[{name}]({name})" for name in files), ""]
    return "\n".join(md)
