"""Which L-BFGS-B driver `macob.learning.lbfgs` picks on the installed scipy, and whether it gives
the public driver's answers (prints only).

    python benchmarks/lbfgs_drivers.py
    PYTHONPATH=DIR python benchmarks/lbfgs_drivers.py   # DIR: `pip install --target DIR
                                                         # numpy==X scipy==Y threadpoolctl`

The module is loaded from this checkout by itself (with `macob.learning._blas` and
`macob.learning.internals`), without the rest of macob, so that any scipy can be tried without
numba or MuJoCo built for its numpy. On 30 random 12-D problems (tanh least squares, box
[-1, 1], budget 200 evaluations) it compares the automatic choice with `driver="public"`: the
points must be equal bit for bit, and both must keep the budget.
"""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import numpy as np
import scipy

PACKAGE = Path(__file__).resolve().parent.parent / "macob"


def load_lbfgs():
    """`macob.learning.lbfgs` from this checkout, without importing the rest of macob."""
    for name, path in (("macob", PACKAGE), ("macob.learning", PACKAGE / "learning")):
        package = types.ModuleType(name)
        package.__path__ = [str(path)]
        sys.modules[name] = package
    for name in ("_blas", "internals", "lbfgs"):
        spec = importlib.util.spec_from_file_location(
            f"macob.learning.{name}", PACKAGE / "learning" / f"{name}.py"
        )
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
    return sys.modules["macob.learning.lbfgs"]


def main() -> None:
    lbfgs = load_lbfgs()
    rng = np.random.default_rng(0)
    largest, kept = 0.0, True
    for _ in range(30):
        a, centre = rng.normal(size=(12, 12)), rng.uniform(-1.2, 1.2, 12)

        def f(x, a=a, centre=centre):
            return np.sum(np.tanh((np.atleast_2d(x) - centre) @ a) ** 2, axis=1)

        x0 = rng.uniform(-1, 1, 12)
        auto = lbfgs.minimize_budgeted(f, x0, maxfun=200)
        public = lbfgs.minimize_budgeted(f, x0, maxfun=200, driver="public")
        largest = max(largest, float(np.abs(auto.x - public.x).max()))
        kept &= auto.nfev <= 200 and public.nfev <= 200
    print(
        f"numpy {np.__version__}, scipy {scipy.__version__}: private driver "
        f"{'used' if lbfgs.private_driver_usable() else 'not used (public fallback)'}; "
        f"automatic against public: largest |dx| {largest:.1e} over 30 problems; "
        f"budget kept: {kept}"
    )


if __name__ == "__main__":
    main()
