"""The claims a study tests: the paper's significant comparisons and the central claim.

    paper_claim_rows(conditions, models)    one row per (paper claim, pair of conditions, model)
    central_claim_rows(conditions)          modular > non-modular, pooled and pairwise
    verdict(p, threshold, floor)            does a one-sided test reproduce a claim at this n?

Every test is a one-sided Mann-Whitney U test (`macob.evaluate.stats.mann_whitney`) on pooled
values: Table I pools the cells of the two spaces of every trial (n = 2 x trials), Table II the
errors of every goal of both spaces of every trial (n = 2 x goals x trials), as the paper does;
the goals of one trial are not independent, so Table II's p-values overstate the evidence.

With n values per condition a p-value cannot go below the test's floor (`smallest_p`): the
paper's bounds (p < 1e-55) came from 200 values per condition, and a study whose floor lies above
a bound can only reproduce the claim's direction ("yes at this n": p < 0.05 and the bound out of
reach), never its bound.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from macob.conditions import Condition
from macob.evaluate import paper
from macob.evaluate.stats import mann_whitney, smallest_p

# The central claim (issue-level demonstration of the paper's finding): thresholds of the
# pooled test and of each pairwise test.
POOLED_P = 0.01
PAIRWISE_P = 0.05
# A direction "reproduces at this n" when the paper's bound is out of reach and p is below this.
DIRECTION_P = 0.05
BASELINES = ("RmB", "F-NN-RGB")
CENTRAL_MODELS = ("NN",)


def verdict(p: float, threshold: float, floor: float) -> str:
    """'yes' (p below the threshold), 'yes at this n' (the threshold is below the smallest p
    these sample sizes allow and p < DIRECTION_P) or 'no'."""
    if p < threshold:
        return "yes"
    if floor >= threshold and p < DIRECTION_P:
        return "yes at this n"
    return "no"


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


def _row(table: str, claim: str, sample_lower: np.ndarray, sample_higher: np.ndarray,
         threshold: float, **fields) -> dict:
    test = mann_whitney(sample_lower, sample_higher)
    floor = smallest_p(test.n_lower, test.n_higher)
    return {"table": table, "claim": claim, **fields, "n_lower": test.n_lower,
            "n_higher": test.n_higher, "U": test.statistic, "p": test.p,
            "smallest_p": floor, "threshold": threshold,
            "verdict": verdict(test.p, threshold, floor)}


def paper_claim_rows(conditions, models) -> list[dict]:
    """One row per (paper claim, pair of conditions, model) the study can test (paper.CLAIMS)."""
    rows = []
    for key, found in _groups(conditions).items():
        for claim in paper.CLAIMS:
            for model in claim.models or (None,):
                if model is not None and model not in models:
                    continue
                values = _values(model)
                for lower, higher in claim.pairs:
                    a, b = found.get((lower, claim.noise)), found.get((higher, claim.noise))
                    if a is None or b is None:
                        continue
                    rows.append(_row(
                        claim.table, claim.text, values(a), values(b), claim.p_below,
                        noise=_noise(a), model=model or "", lower=a.condition.name,
                        higher=b.condition.name, setting="/".join(str(v) for v in key)))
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
                values = _values(model)
                extra = {"noise": noise, "model": model or "",
                         "setting": "/".join(str(v) for v in key)}
                worse = ("+".join(r.condition.arch for r in flat),
                         np.concatenate([values(r) for r in flat]))
                better = ("+".join(r.condition.arch for r in modular),
                          np.concatenate([values(r) for r in modular]))
                rows.append(_oriented_row(table, "modular pooled vs non-modular pooled", worse,
                                          better, POOLED_P, extra))
                for base in (b for b in BASELINES if b in present):
                    for result in modular:
                        rows.append(_oriented_row(
                            table, f"every modular architecture vs {base}",
                            (base, values(present[base])),
                            (result.condition.arch, values(result)), PAIRWISE_P, extra))
    return rows


def _oriented_row(table: str, claim: str, worse: tuple, better: tuple, threshold: float,
                  extra: dict) -> dict:
    """The test that `better` (name, sample) beats `worse`: Table I counts cells (better is
    higher), Table II errors (better is lower)."""
    (lower, x), (higher, y) = (worse, better) if table == "I" else (better, worse)
    return _row(table, claim, x, y, threshold, lower=lower, higher=higher, **extra)


def _noise(result) -> str:
    return "Yes" if result.condition.noise > 0 else "No"


@dataclass(frozen=True)
class Summary:
    """One (claim, noise, model) group of rows: how many pairs reproduce, and the weakest."""

    table: str
    claim: str
    noise: str
    model: str
    pairs: int
    reproduced: int
    weakest: dict

    @property
    def verdict(self) -> str:
        if self.reproduced == self.pairs:
            return self.weakest["verdict"]  # "yes at this n" when any pair is only that
        return "no" if self.pairs == 1 else f"{self.reproduced} of {self.pairs} pairs"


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
                                 sum(r["verdict"] != "no" for r in group), worst))
    return summaries
