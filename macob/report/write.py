"""`write_report(dir)`: the report's files, written into a sweep directory (and a link to its
hand-written `analysis.md`, if it has one); `main_summary(dir)`: the CLI's paragraph naming
them; `write_committed_statistics(dir, conditions)`: the statistics of a committed report
recomputed from its committed files alone."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from macob.atomic import read_json, write_json, write_text
from macob.conditions import load_study
from macob.evaluate.claims import central_claim_rows, paper_claim_rows
from macob.evaluate.discoveries import EVENTS, INTEREST, trial_discoveries
from macob.evaluate.samples import ConditionSample
from macob.report.committed import (
    GOAL_ERRORS,
    TRIALS,
    goal_error_arrays,
    load_samples,
    write_goal_errors,
)
from macob.report.discovery_order import ORDER_TABLE, discovery_order, order_csv
from macob.report.evidence import figure_discoveries, figure_paper_ratios, figure_trial_values
from macob.report.figures import (
    figure_competence,
    figure_end_positions,
    figure_exploration,
    figure_interests,
)
from macob.report.markdown import report_markdown, statistics_markdown
from macob.report.results import ConditionResult, collect
from macob.report.tables import (
    competence_curve_rows,
    exploration_curve_rows,
    fidelity_rows,
    noise_label,
    replay_rows,
    table_i_rows,
    table_ii_rows,
    to_csv,
    trial_rows,
)
from macob.report.video import VIDEO, render_tool_use
from macob.sweep_record import SWEEP_FILE

RATIOS = "paper_ratios.png"
DISCOVERIES = "discoveries.png"
DISCOVERY_TABLE = "discoveries.csv"


def discovery_rows(conditions: Sequence[ConditionResult]) -> list[dict]:
    """One row per finished trial (discoveries.csv): its condition, index and seed, and the
    first iteration (1-based) of each event of `macob.evaluate.discoveries` (hand, stick,
    object; interest for an architecture with an interest per module), None (an empty cell)
    where it never happened."""
    rows = []
    for r in conditions:
        for t in r.trials:
            found = trial_discoveries(t.path)
            rows.append(
                {
                    "condition": r.condition.name,
                    "architecture": r.condition.arch,
                    "noise": r.condition.noise,
                    "index": t.spec.index,
                    "seed": t.spec.seed,
                    **{event: found.get(event) for event in (*EVENTS, INTEREST)},
                }
            )
    return rows


def discoveries(rows: Sequence[dict]) -> dict[str, list[dict]]:
    """{condition label: per trial {event: iteration or None}} of `discovery_rows`, in order
    (the figure's input)."""
    found: dict[str, list[dict]] = {}
    for row in rows:
        label = f"{row['architecture']} ({noise_label(row['noise'])})"
        found.setdefault(label, []).append({e: row[e] for e in (*EVENTS, INTEREST)})
    return found


# A researcher's written reading of a study, kept in its directory; the report links it.
ANALYSIS = "analysis.md"


def statistics_files(
    samples: list[ConditionSample], models: Sequence[str]
) -> tuple[dict[str, list[dict]], dict]:
    """The tables and tests of condition samples (`macob.report.committed.load_samples`): the
    files {name: rows} and the parts of report.md that use them."""
    t1, t2 = table_i_rows(samples), table_ii_rows(samples, models)
    central = central_claim_rows(samples, models)
    tests = paper_claim_rows(samples, models)
    fidelity = fidelity_rows(t1, t2)
    files = {
        "table1.csv": t1,
        "table2.csv": t2,
        "fidelity.csv": fidelity,
        "mannwhitney.csv": [{"source": "central", **r} for r in central]
        + [{"source": "paper", **r} for r in tests],
    }
    return files, {"t1": t1, "t2": t2, "fidelity": fidelity, "central": central, "tests": tests}


def write_report(out: str | Path, video: bool = True) -> Path:
    """Write report.md and its CSV / NPZ / PNG / MP4 files into the sweep directory `out`:
    first trials.csv and goal_errors.npz, then every table and test from them (what a reader of
    the committed files can recompute)."""
    out = Path(out)
    study, conditions = collect(out)
    models = study.evaluation.models
    write_text(out / TRIALS, to_csv(trial_rows(conditions, models)))
    write_goal_errors(out / GOAL_ERRORS, goal_error_arrays(conditions, models))
    samples = load_samples(out, list(study.conditions), models)
    files, parts = statistics_files(samples, models)
    replay = replay_rows(conditions)
    c_curves = competence_curve_rows(conditions, models)
    found = discovery_rows(conditions)
    files.update(
        {
            **({"replay.csv": replay} if replay else {}),
            "exploration_curves.csv": exploration_curve_rows(conditions),
            "competence_curves.csv": c_curves,
            DISCOVERY_TABLE: found,
        }
    )
    for name, rows in files.items():
        write_text(out / name, to_csv(rows))
    orders = discovery_order(found)
    if orders:
        write_text(out / ORDER_TABLE, order_csv(orders))
    listed = [*files, *([ORDER_TABLE] if orders else []), TRIALS, GOAL_ERRORS]

    figures = {
        "ratios": figure_paper_ratios(parts["t1"], parts["t2"], models, out / RATIOS),
        "trial_values": figure_trial_values(samples, out / "trial_values.png"),
        "discoveries": figure_discoveries(discoveries(found), out / DISCOVERIES),
        "fig3": figure_end_positions(conditions, out / "fig3_end_positions.png"),
        "fig4": figure_interests(conditions, out / "fig4_interests.png"),
        "exploration": figure_exploration(conditions, out / "exploration.png"),
        "competence": figure_competence(c_curves, conditions, models, out / "competence.png"),
    }
    if video:
        video_line = render_tool_use(conditions, out / VIDEO)
    else:
        video_line = "Video not rendered (disabled)."
    report = out / "report.md"
    write_text(
        report,
        report_markdown(
            study,
            conditions,
            models,
            **parts,
            figures=figures,
            video_line=video_line,
            history=read_json(out / SWEEP_FILE).get("runs", []),
            files=listed,
            replay=replay,
            analysis=ANALYSIS if (out / ANALYSIS).is_file() else None,
            discoveries=found,
            orders=orders,
        ),
    )
    write_json(
        out / "report.json",
        {
            "figures": figures,
            "video": video_line,
            "files": listed,
            "trials": sum(len(r.trials) for r in conditions),
        },
    )
    return report


def main_summary(out: str | Path) -> str:
    """One paragraph naming where the report's tables and figures are."""
    out = Path(out)
    info = json.loads((out / "report.json").read_text())
    figures = [name for name in info["figures"].values() if name]
    return (
        f"report: {out / 'report.md'} ({info['trials']} trials)\n"
        f"tables: {', '.join(str(out / f) for f in info['files'][:3])}\n"
        f"figures: {', '.join(str(out / f) for f in figures)}\n"
        f"video: {info['video']}"
    )


STATISTICS = "statistics.md"


def write_committed_statistics(directory: str | Path, conditions_file: str | Path) -> Path:
    """Recompute the statistics of a committed report directory from what it commits (its
    trials.csv and, if present, goal_errors.npz) with the conditions file of its study, and
    write table1.csv, mannwhitney.csv, fidelity.csv, paper_ratios.png, trial_values.png and
    statistics.md beside them. Without goal_errors.npz no pooled Table II value exists: its
    table2.csv, if any, is left as it is and statistics.md says it cannot be checked."""
    directory = Path(directory)
    if not (directory / TRIALS).is_file():
        raise ValueError(f"{directory}: no {TRIALS}; expected a report directory")
    study = load_study(conditions_file)
    models = study.evaluation.models
    samples = load_samples(directory, list(study.conditions), models)
    if not any(s.trials for s in samples):
        raise ValueError(f"{directory / TRIALS}: no trial of a condition of {conditions_file}")
    files, parts = statistics_files(samples, models)
    goal_errors = (directory / GOAL_ERRORS).is_file()
    for name in ("table1.csv", "mannwhitney.csv", "fidelity.csv") + (
        ("table2.csv",) if goal_errors else ()
    ):
        write_text(directory / name, to_csv(files[name]))
    figures = {
        "ratios": figure_paper_ratios(parts["t1"], parts["t2"], models, directory / RATIOS),
        "trial_values": figure_trial_values(samples, directory / "trial_values.png"),
    }
    write_text(directory / STATISTICS, statistics_markdown(study, parts, figures, goal_errors))
    return directory / STATISTICS
