"""A new architecture outside the package (docs/architectures.md): competence-proportional model
babbling (competence_babbling.py) beside active model babbling, one short trial each.

    python examples/new_architecture.py [OUT_DIR]        (default: a temporary directory)

The same two in a study: examples/competence_study.toml (`imports = ["competence_babbling.py"]`).
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import macob

sys.path.insert(0, str(Path(__file__).resolve().parent))
import competence_babbling  # noqa: E402,F401  (registers M-NN-CMB)


def main(out: Path):
    arch = macob.ARCHITECTURES["M-NN-CMB"]
    print(
        f"{arch.name}: modular {arch.modular}, model {arch.model}, choice {arch.choice}, "
        f"interest {arch.interest}, reads interest {arch.reads_interest}"
    )
    for name in ("M-NN-AMB", "M-NN-CMB"):
        trial = macob.explore(arch=name, iterations=2000, seed=0, out=out / name)
        shares = np.bincount(trial.module_index, minlength=len(trial.module_names))
        shares = shares / trial.iterations
        top = np.argsort(-shares)[:4]
        cells = sum(
            macob.exploration_cells(trial.layout.project(trial.sensory, s))
            for s in ("magnetic1", "hookloop1")
        )
        print(
            f"{name}: {cells} cells in magnetic1 + hookloop1; most chosen: "
            + ", ".join(f"{trial.module_names[i]} {shares[i]:.0%}" for i in top)
        )


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tmp))
