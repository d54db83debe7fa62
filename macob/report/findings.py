"""The report's findings in prose and tables, each a list of markdown lines.

    picture_lines     per architecture: medians with their 95% intervals over trials
    central_lines     the central claim, with the trial as the unit
    paper_lines       the paper's comparisons, its whole claim set, and how close its medians are
    fidelity_lines    macob's medians over the paper's, with intervals and the exact replica

A study shorter than the paper's leads with what it can show (`picture_lines`,
`central_lines`); what needs the paper's length is one short section (`paper_lines`) pointing to
the committed full-length results.
"""

from __future__ import annotations

from typing import Any

from macob.conditions import Study
from macob.evaluate import paper
from macob.evaluate.claim_summary import summarise
from macob.evaluate.claims import (
    FULL_LENGTH_RESULTS,
    LENGTH_NOTE,
    UNTESTABLE,
    passing_p,
    reproduces,
)
from macob.evaluate.stats import format_p, smallest_p
from macob.report.tables import (
    TABLE_I_TOLERANCE,
    TABLE_II_FACTOR,
    fmt,
    md_table,
    noise_label,
    table_ii_value,
)

UNIT_NOTE = (
    "The trial is the unit: each test compares one value per trial (its mean cells over the "
    "two spaces, or its median error over the goals), one-sided Mann-Whitney U, exact with "
    "ties (the permutation distribution enumerated: `macob.evaluate.stats.exact_mann_whitney`; "
    "Monte-Carlo with its standard error where the enumeration is too large). No p-value can "
    "go below the floor 1 / C(n1 + n2, n1): "
    f"{format_p(smallest_p(10, 10, exact=True))} for 10 trials against 10, "
    f"{format_p(smallest_p(3, 3, exact=True))} for 3 against 3. *pooled values*: the paper's "
    "own test on every space (Table I) or every goal (Table II) of every trial as if "
    "independent; they share the trial's database and the goals are the same in every trial, "
    "so these p-values overstate the evidence (secondary, shown for comparison with the "
    "paper's bounds). Intervals: 95% cluster bootstrap over trials (trials resampled, their "
    "values pooled, the median taken: `macob.evaluate.bootstrap`)."
)


# Below this many trials a percentile bootstrap interval is too narrow to be trusted (3 trials
# have 10 distinct resamples): the report says so.
FEW_TRIALS = 5
FEW_NOTE = (
    f"With fewer than {FEW_TRIALS} trials a condition's bootstrap interval is too "
    "narrow (a resample holds only trials already seen): read it as the spread of its "
    "trials, not as a 95% interval."
)


def _name(row: dict) -> str:
    return f"{row['architecture']} ({noise_label(row['noise'])})"


def _interval(low: float | None, high: float | None, digits: int) -> str:
    return "–" if low is None else f"{low:.{digits}f}-{high:.{digits}f}"


def _ratio(value: float | None, low: float | None, high: float | None) -> str:
    if value is None:
        return "–"
    return f"{value:.2f}" + ("" if low is None else f" ({low:.2f}-{high:.2f})")


def picture_lines(t1: list[dict], t2: list[dict], short: bool = False) -> list[str]:
    """Per condition: the Table I median cells and the Table II NN median error, each with its
    95% interval over trials and (unless the study is `short`er than the paper's) its ratio to
    the paper's."""
    rows = []
    for one in t1:
        nn = {
            k: table_ii_value(t2, one["condition"], "NN", k)
            for k in (
                "median",
                "median_ci_low",
                "median_ci_high",
                "ratio",
                "ratio_ci_low",
                "ratio_ci_high",
            )
        }
        rows.append(
            [
                one["architecture"],
                noise_label(one["noise"]),
                one["trials"],
                fmt(one["median"]),
                _interval(one["median_ci_low"], one["median_ci_high"], 0),
                _ratio(one["ratio"], one["ratio_ci_low"], one["ratio_ci_high"]),
                fmt(nn["median"], 3),
                _interval(nn["median_ci_low"], nn["median_ci_high"], 3),
                _ratio(nn["ratio"], nn["ratio_ci_low"], nn["ratio_ci_high"]),
            ]
        )
    header = [
        "architecture",
        "noise",
        "trials",
        "cells",
        "95% interval",
        "/ paper",
        "NN error",
        "95% interval",
        "/ paper",
    ]
    keep = [i for i in range(len(header)) if not (short and header[i] == "/ paper")]
    return [
        "## Per architecture",
        "",
        "Median cells reached (Table I: magnetic1 and hookloop1, pooled over both spaces "
        "and the trials) and median NN-exploitation error (Table II, arm lengths, pooled "
        "over spaces, goals and trials), each with its 95% cluster-bootstrap interval over "
        "trials"
        + (
            " (the paper's values are for 100,000 iterations: below)."
            if short
            else " and its ratio to the paper's median (with the interval's ratio)."
        )
        + (f" {FEW_NOTE}" if any(0 < r["trials"] < FEW_TRIALS for r in t1) else ""),
        "",
        md_table([header[i] for i in keep], [[row[i] for i in keep] for row in rows]),
        "",
    ]


def _testable(rows: list[dict]) -> tuple[list[dict], str]:
    """The rows whose claim group has a testable pair, and one line naming the groups that are
    untestable at this n (empty when none is)."""
    groups = summarise(rows)
    dropped = [g for g in groups if g.verdict == UNTESTABLE]
    names = {(g.table, g.claim, g.scope, g.noise, g.model) for g in dropped}
    kept = [
        r for r in rows if (r["table"], r["claim"], r["scope"], r["noise"], r["model"]) not in names
    ]
    line = (
        ""
        if not dropped
        else f"{UNTESTABLE.capitalize()} (too few trials for p < 0.05 even when every trial of "
        "one side is above every trial of the other): "
        + "; ".join(
            f"Table {g.table} {g.claim} ({g.noise}{', ' + g.model if g.model else ''})"
            for g in dropped
        )
        + "."
    )
    return kept, line


def needed(row: dict) -> str:
    """A row's bound, and what this study needs instead where that differs (`passing_p`)."""
    asked = passing_p(row["threshold"], row["smallest_p_trials"], row["threshold_at_n"])
    if asked == row["threshold"]:
        return f"< {row['threshold']:g}"
    return f"< {row['threshold']:g} (< {format_p(asked)} at this n)"


HEADER = [
    "table",
    "claim",
    "scope",
    "noise",
    "model",
    "pairs",
    "weakest pair, trials as units: p",
    "floor",
    "needed",
    "reproduces",
    "pooled values: largest p (not independent)",
    "exact replica: every pair passes",
]


def claims_table(rows: list[dict]) -> str:
    """The summaries (`claim_summary.summarise`) of rows, the trial-level test first."""
    return md_table(
        HEADER,
        [
            [
                g.table,
                g.claim,
                "–" if g.scope == paper.SAME else g.scope,
                g.noise,
                g.model or "–",
                g.pairs,
                f"{g.trials_p} ({g.weakest['lower']} vs {g.weakest['higher']})",
                format_p(g.weakest["smallest_p_trials"]),
                needed(g.weakest),
                g.at_this_length,
                g.pooled_p,
                "–" if g.replica_every is None else f"{g.replica_every:.0%}",
            ]
            for g in summarise(rows)
        ],
    )


def central_lines(central: list[dict]) -> list[str]:
    """The central claim: modular architectures explore more and reach goals better."""
    md = [
        "## The central claim: modular architectures explore more and reach goals better",
        "",
        "Per noise level, the 4 modular architectures pooled against RmB, F-NN-RGB and "
        "F-LWLR-RGB pooled (p < 0.01), and every modular architecture against RmB and against "
        "F-NN-RGB (p < 0.05); Table II with NN exploitation. " + UNIT_NOTE,
        "",
    ]
    if not central:
        return md + ["Not testable with the conditions present.", ""]
    kept, line = _testable(central)
    return (
        md
        + ([claims_table(kept)] if kept else [])
        + ([""] if kept and line else [])
        + ([line] if line else [])
        + [""]
    )


def _verdict_note() -> str:
    return (
        "*needed*: the paper's bound, and in brackets what this study needs instead where "
        "that differs: where even the floor is above the bound (the paper's bounds came "
        "from 200 pooled values per condition for Table I, 200,000 for Table II), p < 0.05, "
        "the direction; where the bound is within reach, the bound carried to this n (the "
        "p-value that the weakest effect the bound allows gives with these sizes, "
        "`macob.evaluate.stats.p_at_n`, at most 0.05). *reproduces*: **yes** below the "
        "bound; **yes at this n** below what this study needs; **untestable at this n** when "
        "even the floor is 0.05 or more; **no** otherwise. *scope*: the paper's sentences "
        "are tested whole: its Table I claim also across noise levels (e.g. F-LWLR-RGB with "
        "noise against M-NN-RMB without), its Table II claims also across exploitation "
        "models. *exact replica*: for a Table I claim at the paper's length, the share of "
        "replica studies (as many trials of each condition, each trial the mean of two "
        "values drawn from the paper's Table I distribution: `macob.evaluate.replica`) that "
        "pass every pair of the claim: what this n can show even if macob were the paper. "
        "Every pair: mannwhitney.csv."
    )


def paper_lines(study: Study, tests: list[dict]) -> list[str]:
    """The comparisons the paper reports as significant; for a study shorter than the paper's,
    one short section pointing to the full-length results."""
    short = any(c.iterations < paper.PAPER_ITERATIONS for c in study.conditions)
    title = (
        "## What needs the paper's length"
        if short
        else "## The comparisons the paper reports as significant"
    )
    md = [title, ""]
    if short:
        md += [LENGTH_NOTE, ""]
    if not tests:
        return md + ["None of the paper's comparisons can be made with the conditions present.", ""]
    done = sum(reproduces(r) for r in tests)
    untestable = sum(r["verdict"] == UNTESTABLE for r in tests)
    if untestable == len(tests):
        counted = (
            f"None of the {len(tests)} pairwise comparisons can be tested at this n: too "
            "few trials for p < 0.05 even when every trial of one condition is above "
            "every trial of the other (each pair in mannwhitney.csv)."
        )
    else:
        counted = f"{done} of {len(tests)} pairwise comparisons reproduce at this n" + (
            f"; {untestable} are {UNTESTABLE} (too few trials for p < 0.05 even when "
            "every trial of one condition is above every trial of the other; listed "
            "in mannwhitney.csv)."
            if untestable
            else "."
        )
    md += [counted + " " + _verdict_note(), ""]
    kept, _ = _testable(tests)
    md.append(
        claims_table(kept)
        if kept
        else f"Every comparison is {UNTESTABLE}; at {paper.PAPER_ITERATIONS:,} iterations: "
        f"{FULL_LENGTH_RESULTS}."
    )
    return md + [""]


def fidelity_lines(fidelity: list[dict]) -> list[str]:
    """How close the medians are to the paper's (`tables.fidelity_rows`), with the counts, the
    intervals against the tolerances, and what an exact replica of the paper would give."""

    def mark(
        ratio: float | None, low: float | None, high: float | None, within: bool | None
    ) -> str:
        return "–" if ratio is None else f"{_ratio(ratio, low, high)} ({'yes' if within else 'no'})"

    def replica(r: dict[str, Any]) -> str:
        if r.get("replica_within") is None:
            return "–"
        inside = "inside" if r["in_replica_range"] else "**outside**"
        return (
            f"{r['replica_within']:.0%}; {r['replica_low']:.0f}-{r['replica_high']:.0f} ({inside})"
        )

    def placed(key: str, band: tuple[float, float]) -> str:
        """Where the intervals lie against a tolerance band: wholly above, wholly below."""
        known = [r for r in fidelity if r[f"{key}_ci_low"] is not None]
        if not known:
            return "no intervals"
        above = [r for r in known if r[f"{key}_ci_low"] > band[1]]
        below = [r for r in known if r[f"{key}_ci_high"] < band[0]]
        names = ", ".join(_name(r) for r in above + below)
        over = ", ".join(_name(r) for r in known if r[f"{key}_ci_low"] > 1)
        under = ", ".join(_name(r) for r in known if r[f"{key}_ci_high"] < 1)
        return (
            f"{len(known) - len(above) - len(below)} of {len(known)} intervals reach the "
            f"tolerance"
            + (f"; wholly outside it: {names}" if names else "")
            + (f"; wholly above the paper's median (ratio 1): {over}" if over else "")
            + (f"; wholly below it: {under}" if under else "")
        )

    cells = [r["cells_within"] for r in fidelity if r["cells_within"] is not None]
    errors = [r["nn_error_within"] for r in fidelity if r["nn_error_within"] is not None]
    replicas = [r for r in fidelity if r.get("replica_within") is not None]
    expected = sum(r["replica_within"] for r in replicas)
    outside = [
        f"{r['architecture']} ({noise_label(r['noise'])})"
        for r in replicas
        if not r["in_replica_range"]
    ]
    band_i = (1 - TABLE_I_TOLERANCE, 1 + TABLE_I_TOLERANCE)
    band_ii = (1 / TABLE_II_FACTOR, TABLE_II_FACTOR)
    md = [
        "### Against the paper's medians",
        "",
        f"macob's median over the paper's, with the 95% interval over trials: Table I cells "
        f"(within +-{TABLE_I_TOLERANCE:.0%}: **{sum(cells)} of {len(cells)}** conditions; "
        f"{placed('cells_ratio', band_i)})"
        + (
            f" and Table II NN-exploitation error (within a factor {TABLE_II_FACTOR:g}: "
            f"**{sum(errors)} of {len(errors)}**; {placed('nn_error_ratio', band_ii)})"
            if errors
            else "; no pooled Table II median (no per-goal errors)"
        )
        + ". The forest plot: paper_ratios.png."
        + (f" {FEW_NOTE}" if any(0 < r["trials"] < FEW_TRIALS for r in fidelity) else ""),
        "",
    ]
    if replicas:
        md += [
            f"*Exact replica*: a study drawing as many Table I values (2 spaces x the trials) "
            "from the paper's own distribution (its five numbers, log-linear between them: "
            "`macob.evaluate.replica`; drawn independently, where a trial's two spaces are "
            f"not) has its median within +-{TABLE_I_TOLERANCE:.0%} of the paper's this "
            f"often, and 90% of the time between these two values: **{expected:.1f} of "
            f"{len(replicas)}** medians within +-{TABLE_I_TOLERANCE:.0%} on average; "
            + (
                f"macob's median is outside the replica's 90% range for {', '.join(outside)}."
                if outside
                else "macob's median is inside the replica's 90% range for every condition."
            ),
            "",
        ]
    return md + [
        md_table(
            [
                "architecture",
                "noise",
                "trials",
                "Table I cells / paper (95%)",
                "exact replica: within, 90% range",
                "Table II NN error / paper (95%)",
            ],
            [
                [
                    r["architecture"],
                    noise_label(r["noise"]),
                    r["trials"],
                    mark(
                        r["cells_ratio"],
                        r["cells_ratio_ci_low"],
                        r["cells_ratio_ci_high"],
                        r["cells_within"],
                    ),
                    replica(r),
                    mark(
                        r["nn_error_ratio"],
                        r["nn_error_ratio_ci_low"],
                        r["nn_error_ratio_ci_high"],
                        r["nn_error_within"],
                    ),
                ]
                for r in fidelity
            ],
        ),
        "",
    ]
