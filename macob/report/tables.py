"""The report's tables as rows (one dict per row), as CSV and as markdown.

    table_i_rows              cells reached: min, Q1, median, Q3, max per condition, + paper,
                              the median's and the ratio's bootstrap intervals over trials
    table_ii_rows             median competence error per condition and model, + paper, ratio,
                              intervals
    fidelity_rows             macob's medians over the paper's, within the tolerances?
    replay_rows               noisy conditions: the NN errors' coverage and noise-free replay
    trial_rows                per trial: seed, cells per space, median error per model, seconds
    exploration_curve_rows    cells vs iterations per condition: median, Q1, Q3
    competence_curve_rows     median error vs iterations per condition and model

Tables I and II and the fidelity rows are computed from `ConditionSample`s (the committed
trials.csv and goal_errors.npz, `macob.report.committed`); the others from the sweep's trials.
Cells are pooled over the two spaces and the trials, truncated by `table_i_numbers` (and the
median's interval with them); errors are in arm lengths, Table II's pooled over both spaces and
all goals of all trials at the last checkpoint. Intervals: cluster bootstrap over trials, 95%
(`macob.evaluate.bootstrap`).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from typing import Any

import numpy as np

from macob.evaluate import paper
from macob.evaluate.bootstrap import median_interval
from macob.evaluate.exploration import TABLE_SPACES
from macob.evaluate.replica import replica_median
from macob.evaluate.samples import ConditionSample
from macob.evaluate.stats import FIVE, table_i_numbers
from macob.report.results import ConditionResult


def noise_label(noise: float) -> str:
    """Table I/II's noise column: "No" / "Yes" for the paper's two levels, else the number."""
    flag = paper.paper_noise(noise)
    return f"{noise:g}" if flag is None else ("Yes" if flag else "No")


def noise_title(noise: float) -> str:
    """A panel title's words for a noise level: "no stick noise", "stick noise 0.1"."""
    return "no stick noise" if noise == 0 else f"stick noise {noise:g}"


def _interval(
    sample: ConditionSample, model: str | None, published: float | None, truncate: bool = False
) -> dict:
    """The cluster-bootstrap 95% interval over trials (`macob.evaluate.bootstrap`) of a
    condition's pooled median, and of its ratio to the paper's median; None where there are no
    trials or no pooled values (no per-goal errors committed) or no published value. truncate:
    the bounds truncated to integers with int(), as Table I truncates its median."""
    by_trial = sample.by_trial(model) if sample.trials else None
    if by_trial is None:
        return {
            "median_ci_low": None,
            "median_ci_high": None,
            "ratio_ci_low": None,
            "ratio_ci_high": None,
        }
    low, high = median_interval(by_trial)
    if truncate:
        low, high = int(low), int(high)
    scale = published if published is not None and published > 0 else None
    return {
        "median_ci_low": low,
        "median_ci_high": high,
        "ratio_ci_low": low / scale if scale is not None else None,
        "ratio_ci_high": high / scale if scale is not None else None,
    }


def table_i_rows(samples: list[ConditionSample]) -> list[dict]:
    """Per condition: the five numbers of its pooled cells (truncated, as Table I prints them)
    and the paper's; the ratio of the median to the paper's; the cluster-bootstrap interval of
    the median, truncated like it (so that one trial's interval is its median: 71-71 beside 71,
    not 72-72 from 71.5), and that interval over the paper's median."""
    rows = []
    for sample in samples:
        c = sample.condition
        row: dict[str, Any] = {
            "condition": c.name,
            "architecture": c.arch,
            "noise": c.noise,
            "iterations": c.iterations,
            "trials": sample.trials,
        }
        values = sample.pooled_cells()
        ours: Sequence[int | None] = table_i_numbers(values) if values.size else (None,) * 5
        published: Sequence[int | None] = paper.table_i(c.arch, c.noise) or (None,) * 5
        for key, v, p in zip(FIVE, ours, published, strict=True):
            row[key], row[f"paper_{key}"] = v, p
        row["ratio"] = (
            row["median"] / published[2]  # the printed (truncated) median's
            if row["median"] is not None and published[2]
            else None
        )
        rows.append({**row, **_interval(sample, None, published[2], truncate=True)})
    return rows


def table_ii_rows(samples: list[ConditionSample], models: Sequence[str]) -> list[dict]:
    """One row per (condition, model): the median competence error pooled over its trials,
    spaces and goals at the last checkpoint, the paper's, their ratio, and the cluster-bootstrap
    intervals; the median of the per-trial medians (`trial_median`) and its interval beside
    it. Without committed per-goal errors the pooled median and its intervals are None."""
    rows = []
    for sample in samples:
        c = sample.condition
        for model in models:
            pooled = sample.pooled_errors(model) if sample.trials else None
            median = float(np.median(pooled)) if pooled is not None else None
            published = paper.table_ii(c.arch, c.noise, model)
            rows.append(
                {
                    "condition": c.name,
                    "architecture": c.arch,
                    "noise": c.noise,
                    "trials": sample.trials,
                    "model": model,
                    "median": median,
                    "paper": published,
                    "ratio": median / published if median is not None and published else None,
                    **_interval(sample, model, published),
                    **_trial_median(sample, model),
                }
            )
    return rows


def _trial_median(sample: ConditionSample, model: str) -> dict:
    """The median of a condition's per-trial median errors and its bootstrap interval over
    trials (what trials.csv alone gives), or Nones without trials."""
    if not sample.trials:
        return {"trial_median": None, "trial_median_ci_low": None, "trial_median_ci_high": None}
    values = sample.per_trial(model)
    low, high = median_interval(values[:, None])
    return {
        "trial_median": float(np.median(values)),
        "trial_median_ci_low": low,
        "trial_median_ci_high": high,
    }


def table_ii_value(t2: list[dict], condition: str, model: str, key: str = "median") -> Any:
    """One value of `table_ii_rows`: `key` of (condition, model), or None."""
    return next((r[key] for r in t2 if r["condition"] == condition and r["model"] == model), None)


TABLE_I_TOLERANCE = 0.25  # Table I median within +-25% of the paper's (issue #15's target)
TABLE_II_FACTOR = 1.5  # Table II NN median within a factor 1.5 of the paper's


def fidelity_rows(t1: list[dict], t2: list[dict]) -> list[dict]:
    """Per condition, macob's medians over the paper's: Table I cells (within +-25%?) and Table
    II NN-exploitation error (within a factor 1.5?), each with its cluster-bootstrap interval
    and whether that interval lies wholly above or below the tolerance; None where a value is
    missing. For Table I also, for a condition run at the paper's length (100,000 iterations),
    what an exact replica of the paper would give with as many values
    (`macob.evaluate.replica`): how often its median is within +-25% (`replica_within`), its
    median's 90% range (`replica_low`, `replica_high`), and whether macob's median lies in it.

    t1, t2: rows of `table_i_rows` and `table_ii_rows` (same conditions, same order).
    """
    rows = []
    for one in t1:
        cells = one["ratio"]
        five = tuple(v for key in FIVE if (v := one.get(f"paper_{key}")) is not None)
        at_length = one.get("iterations") == paper.PAPER_ITERATIONS
        replica = (
            replica_median(five, one["trials"] * len(TABLE_SPACES), TABLE_I_TOLERANCE)
            if cells is not None and len(five) == len(FIVE) and at_length
            else None
        )
        error = table_ii_value(t2, one["condition"], "NN", "ratio")
        rows.append(
            {
                "condition": one["condition"],
                "architecture": one["architecture"],
                "noise": one["noise"],
                "trials": one["trials"],
                "iterations": one.get("iterations"),
                "cells_ratio": cells,
                "cells_ratio_ci_low": one["ratio_ci_low"],
                "cells_ratio_ci_high": one["ratio_ci_high"],
                "cells_within": None if cells is None else abs(cells - 1) <= TABLE_I_TOLERANCE,
                "replica_within": None if replica is None else replica.within,
                "replica_low": None if replica is None else replica.low,
                "replica_high": None if replica is None else replica.high,
                "in_replica_range": None
                if replica is None
                else replica.low <= one["median"] <= replica.high,
                "nn_error_ratio": error,
                "nn_error_ratio_ci_low": table_ii_value(t2, one["condition"], "NN", "ratio_ci_low"),
                "nn_error_ratio_ci_high": table_ii_value(
                    t2, one["condition"], "NN", "ratio_ci_high"
                ),
                "nn_error_within": None
                if error is None
                else 1 / TABLE_II_FACTOR <= error <= TABLE_II_FACTOR,
            }
        )
    return rows


def replay_rows(conditions: list[ConditionResult]) -> list[dict]:
    """Per condition whose trials carry an `NNReplay` (the noisy ones): the median NN error, the
    median coverage |goal - stored outcome| and replay |stored outcome - reached| (arm lengths,
    pooled over trials, spaces and goals), and the share of goals whose replay exceeds their
    coverage."""
    rows = []
    for result in conditions:
        trials = [t for t in result.trials if t.replay is not None]
        replays = [t.replay for t in trials if t.replay is not None]
        if not trials:
            continue
        coverage = np.concatenate([r.coverage.ravel() for r in replays])
        replay = np.concatenate([r.replay.ravel() for r in replays])
        known = ~np.isnan(coverage)
        coverage, replay = coverage[known], replay[known]
        c = result.condition
        row = {
            "condition": c.name,
            "architecture": c.arch,
            "noise": c.noise,
            "trials": len(trials),
            "NN": float(np.median(np.concatenate([t.final_errors("NN") for t in trials]))),
            "coverage": None,
            "replay": None,
            "replay_larger": None,
        }
        if known.any():
            row.update(
                coverage=float(np.median(coverage)),
                replay=float(np.median(replay)),
                replay_larger=float(np.mean(replay > coverage)),
            )
        rows.append(row)
    return rows


def trial_rows(conditions: list[ConditionResult], models: Sequence[str]) -> list[dict]:
    """One row per finished trial (trials.csv): its cells, median errors and times."""
    return [
        {
            "condition": r.condition.name,
            "architecture": r.condition.arch,
            "noise": r.condition.noise,
            "index": t.spec.index,
            "seed": t.spec.seed,
            **{f"cells_{s}": t.cells[s] for s in TABLE_SPACES},
            **{f"median_error_{m}": float(np.median(t.final_errors(m))) for m in models},
            "explore_seconds": t.explore_seconds,
            "evaluate_seconds": t.evaluate_seconds,
        }
        for r in conditions
        for t in r.trials
    ]


def exploration_curve_rows(conditions: Sequence[ConditionResult]) -> list[dict]:
    """Per condition and curve point: the quartiles of the cells reached over trials and spaces."""
    rows = []
    for result in conditions:
        if not result.trials:
            continue
        x = result.trials[0].curve_x
        curves = np.array([t.curves[s] for t in result.trials for s in TABLE_SPACES])
        q1, median, q3 = np.percentile(curves, [25, 50, 75], axis=0)
        rows += [
            {
                "condition": result.condition.name,
                "iterations": int(i),
                "q1": a,
                "median": b,
                "q3": c,
            }
            for i, a, b, c in zip(x, q1, median, q3, strict=True)
        ]
    return rows


def competence_curve_rows(
    conditions: Sequence[ConditionResult], models: Sequence[str]
) -> list[dict]:
    """Per condition, model and checkpoint: the pooled median error, the trial medians' Q1, Q3."""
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
                rows.append(
                    {
                        "condition": result.condition.name,
                        "model": model,
                        "iterations": int(size),
                        "median": float(pooled[ci]),
                        "trial_median_q1": float(q1[ci]),
                        "trial_median_q3": float(q3[ci]),
                    }
                )
    return rows


def to_csv(rows: list[dict]) -> str:
    """The rows as CSV text (header from the first row's keys; None as an empty cell)."""
    if not rows:
        return ""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)
    return buffer.getvalue()


def fmt(value: object, digits: int = 3) -> str:
    """A markdown cell: "–" for None, a float with `digits` decimals, anything else as str."""
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def md_table(header: list[str], rows: list[list]) -> str:
    """A markdown table; the cells through `fmt`."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)
