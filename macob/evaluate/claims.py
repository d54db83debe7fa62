"""The claims a study tests: the paper's significant comparisons and the central claim.

    paper_claim_rows(conditions, models)    one row per (paper claim, pair of conditions, model)
    central_claim_rows(conditions)          modular > non-modular, pooled and pairwise
    verdict(p, threshold, floor, at_n)      does a one-sided test reproduce a claim at this n?

Every test is a one-sided Mann-Whitney U test (`macob.evaluate.stats.mann_whitney`) on pooled
values: Table I pools the cells of the two spaces of every trial (n = 2 x trials), Table II the
errors of every goal of both spaces of every trial (n = 2 x goals x trials), each counted as an
independent value, as the paper does. The spaces and goals of one trial share its database, so
these p-values overstate the evidence; each row also carries the same test with the trials as
the units (`p_trials`: a trial's mean cells over its two spaces, or its median error; n =
trials; an exact permutation test, ties included, whose floor is 1 / C(2 trials, trials):
0.05 for 3 trials, 0.014 for 4, 0.004 for 5).

With n values per condition a p-value cannot go below the test's floor (`smallest_p`): the
paper's bounds (p < 1e-55, 1e-100) came from 200 values per condition (Table I) and 200,000
(Table II), and a study whose floor lies above a bound can only reproduce the claim's direction
("yes at this n": p < 0.05). A bound within reach is carried to this n (`threshold_at_n`,
`stats.p_at_n`: the p-value that the weakest effect the bound allows gives with these sizes, at
most 0.05): a row below it reproduces "at this n", its effect at least the paper's. For a Table
I claim at the paper's length, the rows also say how often an exact replica of the paper (its
Table I distributions) with the same sample sizes would pass
(`macob.evaluate.replica.replica_pass_shares`): a claim the paper's own distributions pass only
half the time at this n can fail by chance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from macob.conditions import Condition
from macob.evaluate import paper
from macob.evaluate.replica import replica_pass_shares
from macob.evaluate.stats import format_p, mann_whitney, p_at_n, smallest_p

# The central claim (issue-level demonstration of the paper's finding): thresholds of the
# pooled test and of each pairwise test.
POOLED_P = 0.01
PAIRWISE_P = 0.05
# A direction "reproduces at this n" when the paper's bound is out of reach and p is below this.
DIRECTION_P = 0.05
BASELINES = ("RmB", "F-NN-RGB")
CENTRAL_MODELS = ("NN",)
# The tests with the trials as units are exact permutation tests (ties included) up to this
# many orderings of the two samples (C(8, 4) = 70 for 4 trials against 4).
EXACT_ORDERINGS = 100_000
# Where the repository keeps the studies at the paper's length: the tenth of the paper's study
# (experiments/iros2016-tenth.toml) and more trials of RmB, M-NN-RMB and M-NN-AMB
# (experiments/table1-controls.toml).
FULL_LENGTH_RESULTS = "docs/results/iros2016-tenth/ and docs/results/table1-controls/"
# What the report says under the paper's comparisons when the study is shorter than the paper's.
LENGTH_NOTE = (
    "The paper's comparisons are at 100,000 iterations, and three kinds need that length. "
    "Active against random model babbling (AMB > RMB): the bandit moves to the tools only after "
    "the hand module's interest has decayed. The modular architectures against F-LWLR-RGB, "
    "which explores fast early (docs/results/reference20k.md: the modular NN ones pass it "
    "between 20,000 and 100,000 iterations). With stick noise, M-NN-AMB's competence against "
    "RmB's: the evaluation re-executes without noise the commands of a database explored with "
    "noise (as the paper), and with noise M-NN-AMB's bandit stays long on the hand and the "
    "sticks, so its few object movements are fragile; it is still behind RmB at 40,000 "
    "iterations (docs/results/quick.md) and ahead at 100,000 (10 trials against RmB's 20). In "
    "the macob repository, experiments/iros2016-tenth.toml (14 conditions x 10 trials x "
    "100,000 iterations) and experiments/table1-controls.toml write their reports to "
    f"{FULL_LENGTH_RESULTS}.")


UNTESTABLE = "untestable at this n"


def passing_p(threshold: float, floor: float, threshold_at_n: float | None = None) -> float:
    """The p-value below which a row reproduces its claim at this n.

    threshold: the claim's bound; floor: the smallest p these sample sizes allow;
    threshold_at_n: for a paper claim tested with fewer values than the paper's, the p-value
    that the weakest effect the bound allows gives at this n (`stats.p_at_n`), else None.
    Where the bound is out of reach (floor >= threshold), the direction: DIRECTION_P. Else the
    bound, relaxed to threshold_at_n (at most DIRECTION_P) where the paper had more values: an
    effect at least as large as the paper's bound implies. The carried bound never tightens
    what is asked (the paper's Table I bounds are beyond what its own Table I distributions give
    with its 200 values: docs/results/iros2016-tenth/analysis.md)."""
    asked = DIRECTION_P if floor >= threshold else threshold
    if threshold_at_n is None:
        return asked
    return max(asked, min(threshold_at_n, DIRECTION_P))


def verdict(p: float, threshold: float, floor: float,
            threshold_at_n: float | None = None) -> str:
    """'yes' (p below the threshold), 'yes at this n' (p below `passing_p`: the direction where
    the bound is out of reach, or at least the paper's effect at this n), UNTESTABLE (even
    completely separated samples of these sizes give p >= DIRECTION_P: too few values,
    whatever the data) or 'no'."""
    if p < threshold:
        return "yes"
    if p < passing_p(threshold, floor, threshold_at_n):
        return "yes at this n"
    if floor >= DIRECTION_P:
        return UNTESTABLE
    return "no"


def reproduces(row: dict) -> bool:
    """A row's verdict is 'yes' or 'yes at this n'."""
    return row["verdict"].startswith("yes")


def setting(c: Condition) -> tuple:
    """What must be equal for two conditions to be compared (all but arch and noise)."""
    return (c.env, c.dmp, c.iterations, c.interest_form, c.sigma_ratio)


def _groups(conditions) -> dict[tuple, dict[tuple[str, bool], object]]:
    """Conditions with trials, by setting, then by (architecture, the paper's noise flag)."""
    groups: dict[tuple, dict[tuple[str, bool], object]] = {}
    for result in conditions:
        noisy = paper.paper_noise(result.condition.noise)
        if noisy is not None and result.trials:
            groups.setdefault(setting(result.condition), {})[
                (result.condition.arch, noisy)] = result
    return groups


def _values(model: str | None) -> Callable:
    """The pooled sample of a condition: its cells (Table I) or its errors of `model`."""
    if model is None:
        return lambda result: result.pooled_cells()
    return lambda result: result.pooled_errors(model)


def per_trial(pooled: np.ndarray, trials: int, model: str | None) -> np.ndarray:
    """One value per trial of a pooled sample (trials * k,), in trial order: a trial's mean
    cells over its spaces (Table I, model None) or its median error (Table II)."""
    by_trial = np.asarray(pooled, dtype=float).reshape(trials, -1)
    return by_trial.mean(axis=1) if model is None else np.median(by_trial, axis=1)


def _sample(results, model: str | None) -> tuple[np.ndarray, np.ndarray]:
    """The pooled values and the per-trial values of one or more conditions."""
    values = _values(model)
    pooled = [values(r) for r in results]
    trials = [per_trial(v, len(r.trials), model) for v, r in zip(pooled, results, strict=True)]
    return np.concatenate(pooled), np.concatenate(trials)


def _row(table: str, claim: str, sample_lower: tuple, sample_higher: tuple, threshold: float,
         paper_values: int | None = None, **fields) -> dict:
    """The test that sample_lower < sample_higher, each (pooled values, per-trial values);
    paper_values: for a paper claim, the paper's number of values per condition (its bound is
    then also carried to this n, `threshold_at_n`)."""
    test = mann_whitney(sample_lower[0], sample_higher[0])
    floor = smallest_p(test.n_lower, test.n_higher)
    by_trial = mann_whitney(sample_lower[1], sample_higher[1], EXACT_ORDERINGS)
    at_n = (p_at_n(threshold, paper_values, test.n_lower, test.n_higher)
            if paper_values and min(test.n_lower, test.n_higher) < paper_values else None)
    return {"table": table, "claim": claim, **fields, "n_lower": test.n_lower,
            "n_higher": test.n_higher, "U": test.statistic, "p": test.p,
            "smallest_p": floor, "threshold": threshold, "threshold_at_n": at_n,
            "verdict": verdict(test.p, threshold, floor, at_n),
            "trials_lower": by_trial.n_lower, "trials_higher": by_trial.n_higher,
            "p_trials": by_trial.p,
            "smallest_p_trials": smallest_p(by_trial.n_lower, by_trial.n_higher,
                                            EXACT_ORDERINGS)}


def paper_claim_rows(conditions, models) -> list[dict]:
    """One row per (paper claim, pair of conditions, model) the study can test (paper.CLAIMS)."""
    rows = []
    for key, found in _groups(conditions).items():
        for claim in paper.CLAIMS:
            for model in claim.models or (None,):
                if model is not None and model not in models:
                    continue
                group = []
                for lower, higher in claim.pairs:
                    a, b = found.get((lower, claim.noise)), found.get((higher, claim.noise))
                    if a is None or b is None:
                        continue
                    group.append((_row(
                        claim.table, claim.text, _sample([a], model), _sample([b], model),
                        claim.p_below, paper.PAPER_VALUES[claim.table], noise=_noise(a),
                        model=model or "",
                        lower=a.condition.name, higher=b.condition.name,
                        setting="/".join(str(v) for v in key), iterations=key[2]), [a], [b]))
                rows += _with_replica(group)
    return rows


def central_claim_rows(conditions, models) -> list[dict]:
    """The paper's central finding, per noise level, on Table I and Table II (NN exploitation):
    the modular architectures pooled explore more and reach goals better than the non-modular
    ones pooled (RmB, F-NN-RGB, F-LWLR-RGB; p < POOLED_P), and every modular architecture does
    better than RmB and than F-NN-RGB (p < PAIRWISE_P)."""
    rows = []
    tables = [("I", None)] + [("II", m) for m in CENTRAL_MODELS if m in models]
    for key, found in _groups(conditions).items():
        for noisy in (False, True):
            present = {arch: found[(arch, noisy)] for arch in (*paper.FLAT, *paper.MODULAR)
                       if (arch, noisy) in found}
            modular = [present[a] for a in paper.MODULAR if a in present]
            flat = [present[a] for a in paper.FLAT if a in present]
            if not modular or not flat:
                continue
            noise = _noise(modular[0])
            for table, model in tables:
                extra = {"noise": noise, "model": model or "",
                         "setting": "/".join(str(v) for v in key), "iterations": key[2]}
                rows += _with_replica([_oriented_row(
                    table, "modular pooled vs non-modular pooled", flat, modular, POOLED_P,
                    model, extra)])
                for base in (b for b in BASELINES if b in present):
                    rows += _with_replica([_oriented_row(
                        table, f"every modular architecture vs {base}", [present[base]],
                        [result], PAIRWISE_P, model, extra) for result in modular])
    return rows


def _oriented_row(table: str, claim: str, worse: list, better: list, threshold: float,
                  model: str | None, extra: dict) -> tuple[dict, list, list]:
    """The test that the conditions `better` (pooled) beat `worse`: Table I counts cells (better
    is higher), Table II errors of `model` (better is lower); (row, lower side, higher side)."""
    lower, higher = (worse, better) if table == "I" else (better, worse)
    return (_row(table, claim, _sample(lower, model), _sample(higher, model), threshold,
                 lower=_archs(lower), higher=_archs(higher), **extra), lower, higher)


def _archs(side: list) -> str:
    """The architectures of pooled conditions, joined by '+'."""
    return "+".join(r.condition.arch for r in side)


def _with_replica(group: list[tuple[dict, list, list]]) -> list[dict]:
    """The rows of one claim, each given as (row, its lower side's conditions, its higher
    side's), with what an exact replica of the paper with the same sample sizes would give
    (`macob.evaluate.replica.replica_pass_shares`): `replica_passes`, the share of replicas
    passing the row's pair, and `replica_every`, the share passing every pair of the claim.
    Both are None except for a Table I claim at the paper's length whose conditions the paper's
    Table I has and whose pairs are testable at this n. A pair passes as its verdict would
    reproduce (`passing_p`).
    """
    rows = [row for row, _, _ in group]
    sides = [(lower, higher) for _, lower, higher in group]
    present = {r.condition.arch: r for pair in sides for side in pair for r in side}
    fives = {arch: paper.table_i(arch, r.condition.noise) for arch, r in present.items()}
    if not rows or None in fives.values() or any(
            row["table"] != "I" or row["iterations"] != paper.PAPER_ITERATIONS
            or row["smallest_p"] >= DIRECTION_P for row in rows):
        return [{**row, "replica_passes": None, "replica_every": None} for row in rows]
    sizes = {arch: len(r.pooled_cells()) for arch, r in present.items()}
    passes = replica_pass_shares(fives, sizes, [
        (tuple(r.condition.arch for r in lower), tuple(r.condition.arch for r in higher),
         passing_p(row["threshold"], row["smallest_p"], row["threshold_at_n"]))
        for row, (lower, higher) in zip(rows, sides, strict=True)])
    return [{**row, "replica_passes": share, "replica_every": passes.every}
            for row, share in zip(rows, passes.pairs, strict=True)]


def _noise(result) -> str:
    return "Yes" if result.condition.noise > 0 else "No"


@dataclass(frozen=True)
class Summary:
    """One (claim, noise, model) group of rows: how many pairs reproduce, how many are
    untestable at this n, and the weakest."""

    table: str
    claim: str
    noise: str
    model: str
    pairs: int
    reproduced: int
    weakest: dict
    weakest_by_trials: dict
    untestable: int = 0  # pairs whose samples are too small for p < DIRECTION_P

    @property
    def verdict(self) -> str:
        if self.reproduced == self.pairs:
            return self.weakest["verdict"]  # "yes at this n" when any pair is only that
        if self.untestable == self.pairs:
            return UNTESTABLE
        if self.pairs == 1:
            return "no"
        untestable = f", {self.untestable} {UNTESTABLE}" if self.untestable else ""
        return f"{self.reproduced} of {self.pairs} pairs{untestable}"

    @property
    def at_this_length(self) -> str:
        """The verdict, and for a claim that does not reproduce in a study shorter than the
        paper's, its length and where the full-length results are."""
        iterations = self.weakest.get("iterations")
        if self.reproduced == self.pairs or self.untestable == self.pairs or \
                iterations is None or iterations >= paper.PAPER_ITERATIONS:
            return self.verdict
        return (f"{self.verdict} at {iterations:,} iterations (at {paper.PAPER_ITERATIONS:,}: "
                f"{FULL_LENGTH_RESULTS})")

    @property
    def replica_every(self) -> float | None:
        """The share of exact replicas passing every pair of the claim, or None."""
        return self.weakest.get("replica_every")

    @property
    def trials_p(self) -> str:
        """The largest p over the pairs with the trials as units, and that test's floor."""
        row = self.weakest_by_trials
        return f"{format_p(row['p_trials'])} (floor {format_p(row['smallest_p_trials'])})"


def summarise(rows: list[dict]) -> list[Summary]:
    """Rows grouped by (table, claim, noise, model, setting), in their order."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        key = (row["table"], row["claim"], row["noise"], row["model"], row["setting"])
        groups.setdefault(key, []).append(row)
    summaries = []
    for (table, claim, noise, model, _), group in groups.items():
        worst = max(group, key=lambda r: (r["verdict"] != "yes", r["p"]))
        summaries.append(Summary(table, claim, noise, model, len(group),
                                 sum(reproduces(r) for r in group), worst,
                                 max(group, key=lambda r: r["p_trials"]),
                                 sum(r["verdict"] == UNTESTABLE for r in group)))
    return summaries
