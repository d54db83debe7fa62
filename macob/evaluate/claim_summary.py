"""The rows of `macob.evaluate.claims` grouped into the report's claims: one `Summary` per
(table, claim, scope, noise, model, setting), the weakest pair with the trials as units deciding.

    summarise(rows)      -> [Summary]   in the rows' order
"""

from __future__ import annotations

from dataclasses import dataclass

from macob.evaluate import paper
from macob.evaluate.claims import FULL_LENGTH_RESULTS, UNTESTABLE, reproduces
from macob.evaluate.stats import format_p


@dataclass(frozen=True)
class Summary:
    """One (claim, scope, noise, model) group of rows: how many pairs reproduce, how many are
    untestable at this n, the weakest pair with the trials as units (which decides) and the
    weakest pooled one (the paper's test, secondary; None where not committed)."""

    table: str
    claim: str
    scope: str
    noise: str
    model: str
    pairs: int
    reproduced: int
    weakest: dict
    weakest_pooled: dict | None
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
        if (
            self.reproduced == self.pairs
            or self.untestable == self.pairs
            or iterations is None
            or iterations >= paper.PAPER_ITERATIONS
        ):
            return self.verdict
        return (
            f"{self.verdict} at {iterations:,} iterations (at {paper.PAPER_ITERATIONS:,}: "
            f"{FULL_LENGTH_RESULTS})"
        )

    @property
    def replica_every(self) -> float | None:
        """The share of exact replicas passing every pair of the claim, or None."""
        return self.weakest.get("replica_every")

    @property
    def trials_p(self) -> str:
        """The largest p over the pairs with the trials as units, with its standard error
        where it is Monte-Carlo."""
        row = self.weakest
        if row["p_trials_method"] == "monte-carlo":
            return f"{format_p(row['p_trials'])} +- {row['p_trials_error']:.1g} (Monte-Carlo)"
        return format_p(row["p_trials"])

    @property
    def pooled_p(self) -> str:
        """The largest pooled p over the pairs (the paper's test), or why there is none."""
        if self.weakest_pooled is None:
            return "no per-goal errors"
        return format_p(self.weakest_pooled["p_pooled"])


def summarise(rows: list[dict]) -> list[Summary]:
    """Rows grouped by (table, claim, scope, noise, model, setting), in their order."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        key = (row["table"], row["claim"], row["scope"], row["noise"], row["model"], row["setting"])
        groups.setdefault(key, []).append(row)
    summaries = []
    for (table, claim, scope, noise, model, _), group in groups.items():
        worst = max(group, key=lambda r: (r["verdict"] != "yes", r["p_trials"]))
        pooled = [r for r in group if r["p_pooled"] is not None]
        summaries.append(
            Summary(
                table,
                claim,
                scope,
                noise,
                model,
                len(group),
                sum(reproduces(r) for r in group),
                worst,
                max(pooled, key=lambda r: r["p_pooled"]) if pooled else None,
                sum(r["verdict"] == UNTESTABLE for r in group),
            )
        )
    return summaries
