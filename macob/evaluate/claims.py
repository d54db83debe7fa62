"""The claims a study tests: the paper's significant comparisons and the central claim.

    paper_claim_rows(samples, models)      one row per (paper claim, pair of sides)
    central_claim_rows(samples, models)    modular > non-modular, pooled and pairwise
    verdict(p, threshold, floor, at_n)     does a one-sided test reproduce a claim at this n?

samples: `macob.evaluate.samples.ConditionSample`s. The unit is the trial: every row's verdict
comes from a one-sided Mann-Whitney U test on one value per trial (its mean cells over the two
Table I spaces, or its median error), exact with ties (`stats.exact_mann_whitney`: the
permutation distribution enumerated; Monte-Carlo with its standard error beyond
`stats.EXACT_CELLS`), whose floor is 1 / C(n1 + n2, n1): 0.05 for 3 trials against 3, 5.4e-6
for 10 against 10, 7.3e-12 for 20 against 20. The paper's own test, on pooled values (Table I:
the cells of the two spaces of every trial; Table II: the errors of every goal of both spaces
of every trial, each counted as an independent value), is kept as a secondary column
(`p_pooled`): the spaces and goals of one trial share its database, and the same goals are
reused in every trial, so it overstates the evidence, Table II's most. It is absent where the
per-goal errors are not committed.

A p-value cannot go below the test's floor (`smallest_p`): the paper's bounds (p < 1e-55,
1e-100) came from 200 pooled values per condition (Table I) and 200,000 (Table II), and a
study whose floor lies above a bound can only reproduce the claim's direction ("yes at this n":
p < 0.05). A bound within reach is carried to this n (`threshold_at_n`, `stats.p_at_n`: the
p-value that the weakest effect the bound allows gives with these sizes, at most 0.05). For a
Table I claim at the paper's length, the rows also say how often an exact replica of the paper
(its Table I distributions) with as many trials would pass
(`macob.evaluate.replica.replica_pass_shares`): a claim the paper's own distributions pass only
half the time at this n can fail by chance.

The paper's claims are tested whole: its Table I "every flat architecture below every modular
one" also across noise levels (F-LWLR-RGB with noise against M-NN-RMB without), its Table II
claims also across exploitation models (`paper.ACROSS_NOISE`, `paper.ACROSS_MODELS`).
"""

from __future__ import annotations

from collections.abc import Collection, Iterable

import numpy as np

from macob.conditions import Condition
from macob.evaluate import paper
from macob.evaluate.replica import replica_pass_shares
from macob.evaluate.samples import ConditionSample
from macob.evaluate.stats import exact_mann_whitney, mann_whitney, p_at_n, smallest_p

# The central claim (issue-level demonstration of the paper's finding): thresholds of the
# pooled test and of each pairwise test.
POOLED_P = 0.01
PAIRWISE_P = 0.05
# A direction "reproduces at this n" when the paper's bound is out of reach and p is below this.
DIRECTION_P = 0.05
BASELINES = ("RmB", "F-NN-RGB")
CENTRAL_MODELS = ("NN",)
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
    "iterations (docs/results/quick.md) and ahead at 100,000, with the trial as the unit at p = "
    "0.041 with 10 trials against RmB's 20 (docs/results/table1-controls/) and p = 0.16 with 10 "
    "against 10 (docs/results/iros2016-tenth/). In "
    "the macob repository, experiments/iros2016-tenth.toml (14 conditions x 10 trials x "
    "100,000 iterations) and experiments/table1-controls.toml write their reports to "
    f"{FULL_LENGTH_RESULTS}."
)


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


def verdict(p: float, threshold: float, floor: float, threshold_at_n: float | None = None) -> str:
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
    return (c.env, c.dmp, c.iterations, c.interest_form, c.sigma_ratio, c.regression)


def _groups(
    samples: Iterable[ConditionSample],
) -> dict[tuple, dict[tuple[str, bool], ConditionSample]]:
    """Conditions with trials, by setting, then by (architecture, the paper's noise flag)."""
    groups: dict[tuple, dict[tuple[str, bool], ConditionSample]] = {}
    for sample in samples:
        noisy = paper.paper_noise(sample.condition.noise)
        if noisy is not None and sample.trials:
            groups.setdefault(setting(sample.condition), {})[(sample.condition.arch, noisy)] = (
                sample
            )
    return groups


def _sample(
    sides: list[tuple[ConditionSample, str | None]],
) -> tuple[np.ndarray | None, np.ndarray]:
    """The pooled values (None where not committed) and the per-trial values of one or more
    (condition sample, model) sides; model None for Table I."""
    pooled = [p for sample, model in sides if (p := sample.pooled(model)) is not None]
    trials = np.concatenate([sample.per_trial(model) for sample, model in sides])
    return (np.concatenate(pooled) if len(pooled) == len(sides) else None), trials


def _row(
    table: str,
    claim: str,
    smaller: tuple,
    larger: tuple,
    threshold: float,
    paper_values: int | None = None,
    **fields: object,
) -> dict:
    """The test that smaller < larger, each (pooled values or None, per-trial values); the
    trial test decides the verdict. paper_values: for a paper claim, the paper's number of values
    per condition (its bound is then also carried to this n, `threshold_at_n`)."""
    by_trial = exact_mann_whitney(smaller[1], larger[1])
    floor = smallest_p(by_trial.n_lower, by_trial.n_higher, exact=True)
    at_n = (
        p_at_n(threshold, paper_values, by_trial.n_lower, by_trial.n_higher)
        if paper_values
        else None
    )
    row = {
        "table": table,
        "claim": claim,
        **fields,
        "trials_lower": by_trial.n_lower,
        "trials_higher": by_trial.n_higher,
        "U_trials": by_trial.statistic,
        "p_trials": by_trial.p,
        "p_trials_method": by_trial.method,
        "p_trials_error": by_trial.p_error,
        "smallest_p_trials": floor,
        "threshold": threshold,
        "threshold_at_n": at_n,
        "verdict": verdict(by_trial.p, threshold, floor, at_n),
        "n_lower": None,
        "n_higher": None,
        "U_pooled": None,
        "p_pooled": None,
        "smallest_p_pooled": None,
    }
    if smaller[0] is not None and larger[0] is not None:
        pooled = mann_whitney(smaller[0], larger[0])
        row.update(
            n_lower=pooled.n_lower,
            n_higher=pooled.n_higher,
            U_pooled=pooled.statistic,
            p_pooled=pooled.p,
            smallest_p_pooled=smallest_p(pooled.n_lower, pooled.n_higher),
        )
    return row


def _side_label(sample: ConditionSample, model: str | None, claim: paper.Claim) -> str:
    """A side's name in a row: the condition, with its model where the claim crosses models."""
    return sample.condition.name + (f" ({model})" if claim.scope == paper.ACROSS_MODELS else "")


def paper_claim_rows(samples: Iterable[ConditionSample], models: Collection[str]) -> list[dict]:
    """One row per (paper claim, pair of sides) the study can test (paper.CLAIMS)."""
    rows = []
    for key, found in _groups(samples).items():
        for claim in paper.CLAIMS:
            group = []
            for (la, ln, lm), (ha, hn, hm) in claim.pairs:
                a, b = found.get((la, ln)), found.get((ha, hn))
                if (
                    a is None
                    or b is None
                    or any(m is not None and m not in models for m in (lm, hm))
                ):
                    continue
                group.append(
                    (
                        _row(
                            claim.table,
                            claim.text,
                            _sample([(a, lm)]),
                            _sample([(b, hm)]),
                            claim.p_below,
                            paper.PAPER_VALUES[claim.table],
                            scope=claim.scope,
                            noise=claim.noise,
                            model=claim.model,
                            lower=_side_label(a, lm, claim),
                            higher=_side_label(b, hm, claim),
                            setting="/".join(str(v) for v in key),
                            iterations=key[2],
                        ),
                        [a],
                        [b],
                    )
                )
            rows += _with_replica(group)
    return rows


def central_claim_rows(samples: Iterable[ConditionSample], models: Collection[str]) -> list[dict]:
    """The paper's central finding, per noise level, on Table I and Table II (NN exploitation):
    the modular architectures pooled explore more and reach goals better than the non-modular
    ones pooled (RmB, F-NN-RGB, F-LWLR-RGB; p < POOLED_P), and every modular architecture does
    better than RmB and than F-NN-RGB (p < PAIRWISE_P)."""
    rows = []
    tables = [("I", None)] + [("II", m) for m in CENTRAL_MODELS if m in models]
    for key, found in _groups(samples).items():
        for noisy in (False, True):
            present = {
                arch: found[(arch, noisy)]
                for arch in (*paper.FLAT, *paper.MODULAR)
                if (arch, noisy) in found
            }
            modular = [present[a] for a in paper.MODULAR if a in present]
            flat = [present[a] for a in paper.FLAT if a in present]
            if not modular or not flat:
                continue
            noise = _noise(modular[0])
            for table, model in tables:
                extra = {
                    "scope": paper.SAME,
                    "noise": noise,
                    "model": model or "",
                    "setting": "/".join(str(v) for v in key),
                    "iterations": key[2],
                }
                rows += _with_replica(
                    [
                        _oriented_row(
                            table,
                            "modular pooled vs non-modular pooled",
                            flat,
                            modular,
                            POOLED_P,
                            model,
                            extra,
                        )
                    ]
                )
                for base in (b for b in BASELINES if b in present):
                    rows += _with_replica(
                        [
                            _oriented_row(
                                table,
                                f"every modular architecture vs {base}",
                                [present[base]],
                                [result],
                                PAIRWISE_P,
                                model,
                                extra,
                            )
                            for result in modular
                        ]
                    )
    return rows


def _oriented_row(
    table: str,
    claim: str,
    worse: list[ConditionSample],
    better: list[ConditionSample],
    threshold: float,
    model: str | None,
    extra: dict,
) -> tuple[dict, list, list]:
    """The test that the conditions `better` (pooled) beat `worse`: Table I counts cells (better
    is higher), Table II errors of `model` (better is lower); (row, lower side, higher side)."""
    lower, higher = (worse, better) if table == "I" else (better, worse)
    return (
        _row(
            table,
            claim,
            _sample([(r, model) for r in lower]),
            _sample([(r, model) for r in higher]),
            threshold,
            lower=_archs(lower),
            higher=_archs(higher),
            **extra,
        ),
        lower,
        higher,
    )


def _archs(side: list[ConditionSample]) -> str:
    """The architectures of pooled conditions, joined by '+'."""
    return "+".join(r.condition.arch for r in side)


def _with_replica(group: list[tuple[dict, list, list]]) -> list[dict]:
    """The rows of one claim, each given as (row, its lower side's conditions, its higher
    side's), with what an exact replica of the paper with the same sample sizes would give
    (`macob.evaluate.replica.replica_pass_shares`): `replica_passes`, the share of replicas
    passing the row's pair, and `replica_every`, the share passing every pair of the claim.
    Both are None except for a Table I claim at the paper's length whose conditions the paper's
    Table I has and whose pairs are testable at this n. A replica trial is the mean of two
    values drawn from the paper's distribution (its two spaces, drawn independently), compared
    trial against trial; a pair passes as its verdict would reproduce (`passing_p`).
    """
    rows = [row for row, _, _ in group]
    sides = [(lower, higher) for _, lower, higher in group]
    present = {r.condition.name: r for pair in sides for side in pair for r in side}
    tables = {
        name: paper.table_i(r.condition.arch, r.condition.noise) for name, r in present.items()
    }
    fives = {name: five for name, five in tables.items() if five is not None}
    if (
        not rows
        or len(fives) < len(tables)
        or any(
            row["table"] != "I"
            or row["iterations"] != paper.PAPER_ITERATIONS
            or row["smallest_p_trials"] >= DIRECTION_P
            for row in rows
        )
    ):
        return [{**row, "replica_passes": None, "replica_every": None} for row in rows]
    sizes = {name: r.trials for name, r in present.items()}
    passes = replica_pass_shares(
        fives,
        sizes,
        [
            (
                tuple(r.condition.name for r in lower),
                tuple(r.condition.name for r in higher),
                passing_p(row["threshold"], row["smallest_p_trials"], row["threshold_at_n"]),
            )
            for row, (lower, higher) in zip(rows, sides, strict=True)
        ],
        values_per_trial=2,
    )
    return [
        {**row, "replica_passes": share, "replica_every": passes.every}
        for row, share in zip(rows, passes.pairs, strict=True)
    ]


def _noise(result: ConditionSample) -> str:
    return "Yes" if result.condition.noise > 0 else "No"
