"""The published numbers of Forestier & Oudeyer (IROS 2016), Tables I and II, and the comparisons
the paper reports as significant (spec section 8).

The paper's conditions are (architecture, environment noise) with noise 0 ("No") or 0.1 ("Yes",
stick-angle noise in units of pi); every value is over 100 trials of 100,000 iterations.
"""

from __future__ import annotations

from dataclasses import dataclass

from macob.learning import MODELS

PAPER_NOISE = 0.1
PAPER_TRIALS = 100
PAPER_ITERATIONS = 100_000
PAPER_GOALS = 1000
# Values per condition behind the paper's tests: Table I pools 2 spaces x 100 trials, Table II
# 2 spaces x 1,000 goals x 100 trials.
PAPER_VALUES = {"I": 2 * PAPER_TRIALS, "II": 2 * PAPER_GOALS * PAPER_TRIALS}

FLAT = ("RmB", "F-NN-RGB", "F-LWLR-RGB")
MODULAR = ("M-NN-RMB", "M-NN-AMB", "M-LWLR-RMB", "M-LWLR-AMB")
RMB = ("M-NN-RMB", "M-LWLR-RMB")
AMB = ("M-NN-AMB", "M-LWLR-AMB")

# Table I: reached cells in magnetic1 and hookloop1, pooled over 2 spaces x 100 trials:
# (architecture, noisy) -> (min, Q1, median, Q3, max), each truncated to an int.
TABLE_I: dict[tuple[str, bool], tuple[int, int, int, int, int]] = {
    ("RmB", False): (57, 67, 73, 78, 93),
    ("RmB", True): (62, 75, 80, 85, 100),
    ("F-NN-RGB", False): (1, 1, 14, 89, 380),
    ("F-NN-RGB", True): (1, 1, 16, 116, 746),
    ("F-LWLR-RGB", False): (98, 203, 245, 294, 442),
    ("F-LWLR-RGB", True): (182, 319, 387, 486, 818),
    ("M-NN-RMB", False): (285, 374, 415, 456, 682),
    ("M-NN-RMB", True): (356, 455, 508, 563, 763),
    ("M-NN-AMB", False): (88, 452, 536, 668, 1380),
    ("M-NN-AMB", True): (156, 431, 517, 721, 1453),
    ("M-LWLR-RMB", False): (368, 512, 555, 607, 801),
    ("M-LWLR-RMB", True): (449, 574, 623, 691, 906),
    ("M-LWLR-AMB", False): (456, 743, 870, 1046, 1440),
    ("M-LWLR-AMB", True): (522, 811, 987, 1153, 1752),
}

# Table II: median competence error (L2, final 2-D position) at 100k iterations, pooled over 2
# spaces x 1000 goals x 100 trials: (architecture, noisy) -> one per model of MODELS (NN, LWLR).
TABLE_II: dict[tuple[str, bool], tuple[float, float]] = {
    ("RmB", False): (0.185, 0.711),
    ("RmB", True): (0.307, 0.871),
    ("F-NN-RGB", False): (0.745, 1.018),
    ("F-NN-RGB", True): (1.174, 1.253),
    ("F-LWLR-RGB", False): (0.123, 0.171),
    ("F-LWLR-RGB", True): (0.376, 0.422),
    ("M-NN-RMB", False): (0.046, 0.050),
    ("M-NN-RMB", True): (0.248, 0.261),
    ("M-NN-AMB", False): (0.035, 0.037),
    ("M-NN-AMB", True): (0.285, 0.300),
    ("M-LWLR-RMB", False): (0.038, 0.039),
    ("M-LWLR-RMB", True): (0.216, 0.227),
    ("M-LWLR-AMB", False): (0.026, 0.026),
    ("M-LWLR-AMB", True): (0.215, 0.226),
}


def paper_noise(noise: float) -> bool | None:
    """The paper's noise condition of a noise level: False (0), True (0.1), None (neither)."""
    if noise == 0:
        return False
    if abs(noise - PAPER_NOISE) < 1e-12:
        return True
    return None


def table_i(arch: str, noise: float) -> tuple[int, ...] | None:
    """The paper's Table I row (min, Q1, median, Q3, max) of a condition, or None."""
    noisy = paper_noise(noise)
    return None if noisy is None else TABLE_I.get((arch, noisy))


def table_ii(arch: str, noise: float, model: str) -> float | None:
    """The paper's Table II median error of a condition and exploitation model, or None."""
    noisy = paper_noise(noise)
    row = None if noisy is None else TABLE_II.get((arch, noisy))
    return None if row is None or model not in MODELS else row[MODELS.index(model)]


# One side of a comparison: (architecture, the paper's noise flag, exploitation model or None
# for Table I).
Side = tuple[str, bool, "str | None"]
SAME = "as each noise level and model"  # a claim's pairs within one noise level and model
ACROSS_NOISE = "across noise levels"
ACROSS_MODELS = "across exploitation models"


@dataclass(frozen=True)
class Claim:
    """A significant difference the paper reports: `lower` < `higher` (one-sided Mann-Whitney U).

    table: "I" (cells reached, larger is better: lower = worse) or "II" (competence error,
        smaller is better: lower = better)
    pairs: (side with the smaller values, side with the larger values), each a Side
    noise: the paper's noise flag of the pairs ("No", "Yes") or ACROSS_NOISE
    model: the exploitation model of the pairs ("" for Table I, "NN", "LWLR") or ACROSS_MODELS
    p_below: the bound the paper gives
    scope: SAME, or how the pairs cross what the paper's sentence includes (ACROSS_NOISE: its
        Table I claim is over all 14 conditions, e.g. F-LWLR-RGB with noise against M-NN-RMB
        without; ACROSS_MODELS: its Table II claims are over (architecture, model) columns)
    """

    table: str
    text: str
    pairs: tuple[tuple[Side, Side], ...]
    noise: str
    model: str
    p_below: float
    scope: str = SAME


def _flag(noisy: bool) -> str:
    return "Yes" if noisy else "No"


def _claims() -> tuple[Claim, ...]:
    flat_text = "every flat architecture reaches fewer cells than every modular one"
    claims = [
        Claim(
            "I",
            flat_text,
            tuple(((f, noisy, None), (m, noisy, None)) for f in FLAT for m in MODULAR),
            _flag(noisy),
            "",
            0.05,
        )
        for noisy in (False, True)
    ]
    claims.append(
        Claim(
            "I",
            flat_text,
            tuple(
                ((f, a, None), (m, not a, None))
                for a in (False, True)
                for f in FLAT
                for m in MODULAR
            ),
            ACROSS_NOISE,
            "",
            0.05,
            ACROSS_NOISE,
        )
    )
    claims += [
        Claim(
            "I",
            "M-NN-RMB < M-NN-AMB",
            ((("M-NN-RMB", False, None), ("M-NN-AMB", False, None)),),
            "No",
            "",
            1e-23,
        ),
        Claim(
            "I",
            "M-LWLR-RMB < M-LWLR-AMB",
            ((("M-LWLR-RMB", False, None), ("M-LWLR-AMB", False, None)),),
            "No",
            "",
            1e-55,
        ),
        Claim(
            "I",
            "M-LWLR-RMB < M-LWLR-AMB",
            ((("M-LWLR-RMB", True, None), ("M-LWLR-AMB", True, None)),),
            "Yes",
            "",
            1e-39,
        ),
    ]
    flat_ii = "every flat architecture has a larger error than every modular one"
    rmb_ii = "every RMB condition has a larger error than every AMB condition"
    for noisy in (False, True):
        for model in MODELS:
            claims.append(
                Claim(
                    "II",
                    flat_ii,
                    tuple(((m, noisy, model), (f, noisy, model)) for f in FLAT for m in MODULAR),
                    _flag(noisy),
                    model,
                    1e-100,
                )
            )
        claims.append(
            Claim(
                "II",
                flat_ii,
                tuple(
                    ((m, noisy, a), (f, noisy, b))
                    for a in MODELS
                    for b in MODELS
                    if a != b
                    for f in FLAT
                    for m in MODULAR
                ),
                _flag(noisy),
                ACROSS_MODELS,
                1e-100,
                ACROSS_MODELS,
            )
        )
    for model in MODELS:
        claims.append(
            Claim(
                "II",
                rmb_ii,
                tuple(((a, False, model), (r, False, model)) for r in RMB for a in AMB),
                "No",
                model,
                0.05,
            )
        )
    claims.append(
        Claim(
            "II",
            rmb_ii,
            tuple(
                ((a, False, x), (r, False, y))
                for x in MODELS
                for y in MODELS
                if x != y
                for r in RMB
                for a in AMB
            ),
            "No",
            ACROSS_MODELS,
            0.05,
            ACROSS_MODELS,
        )
    )
    return tuple(claims)


CLAIMS = _claims()
