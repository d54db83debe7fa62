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


@dataclass(frozen=True)
class Claim:
    """A significant difference the paper reports: `lower` < `higher` (one-sided Mann-Whitney U).

    table: "I" (cells reached, larger is better: lower = worse) or "II" (competence error,
        smaller is better: lower = better)
    pairs: (architecture with the smaller values, architecture with the larger values)
    noise: the paper's noise condition (False: no noise, True: 0.1)
    models: the exploitation models it covers (Table II), () for Table I
    p_below: the bound the paper gives
    """

    table: str
    text: str
    pairs: tuple[tuple[str, str], ...]
    noise: bool
    models: tuple[str, ...]
    p_below: float


def _claims() -> tuple[Claim, ...]:
    every_flat_modular = tuple((f, m) for f in FLAT for m in MODULAR)
    every_modular_flat = tuple((m, f) for f in FLAT for m in MODULAR)
    every_amb_rmb = tuple((a, r) for r in RMB for a in AMB)
    claims = []
    for noisy in (False, True):
        claims.append(Claim("I", "every flat architecture reaches fewer cells than every modular "
                            "one", every_flat_modular, noisy, (), 0.05))
    claims += [
        Claim("I", "M-NN-RMB < M-NN-AMB", (("M-NN-RMB", "M-NN-AMB"),), False, (), 1e-23),
        Claim("I", "M-LWLR-RMB < M-LWLR-AMB", (("M-LWLR-RMB", "M-LWLR-AMB"),), False, (), 1e-55),
        Claim("I", "M-LWLR-RMB < M-LWLR-AMB", (("M-LWLR-RMB", "M-LWLR-AMB"),), True, (), 1e-39),
    ]
    for noisy in (False, True):
        claims.append(Claim("II", "every flat architecture has a larger error than every "
                            "modular one", every_modular_flat, noisy, MODELS, 1e-100))
    claims.append(Claim("II", "every RMB condition has a larger error than every AMB condition",
                        every_amb_rmb, False, MODELS, 0.05))
    return tuple(claims)


CLAIMS = _claims()
