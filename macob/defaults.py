"""The one place of the trial settings' defaults that layers below `TrialConfig` also use.

`macob.exploration.config.TrialConfig` takes its defaults from here, and so do the explorer
(`Explorer`), the interest model and the exploration noise of `macob.learning`, which sit below
it and cannot import it.

    INTEREST_FORM     "code": learning progress as the original code ("paper": Eq. 2)
    SIGMA_RATIO       0.01: exploration noise std / motor range
    REGRESSION        "gram": the LWLR models' least squares ("pinv": the original's formula)
    CHECKPOINT_EVERY  2000: iterations between a trial's commits
"""

INTEREST_FORM = "code"
SIGMA_RATIO = 0.01
REGRESSION = "gram"
CHECKPOINT_EVERY = 2000
