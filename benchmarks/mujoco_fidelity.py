"""Cells reached by MuJoCo trials (RmB, M-NN-RMB, M-NN-AMB x seeds 0-4 x 20,000 iterations),
written to a JSON file: run it on two checkouts to compare a change of the physics.

    PYTHONPATH=<checkout> python benchmarks/mujoco_fidelity.py OUT.json
"""

import json
import sys
import tempfile
import time

import macob
from macob.evaluate.exploration import TABLE_SPACES, exploration_cells

out = sys.argv[1]
res = {}
for arch in ["RmB", "M-NN-RMB", "M-NN-AMB"]:
    for seed in range(5):
        with tempfile.TemporaryDirectory() as d:
            t = time.process_time()
            tr = macob.explore(
                arch=arch,
                env="mujoco",
                iterations=20000,
                seed=seed,
                out=f"{d}/t",
                checkpoint_every=5000,
            )
            cells = [int(exploration_cells(tr.layout.project(tr.sensory, s))) for s in TABLE_SPACES]
            res[f"{arch}/{seed}"] = cells
            print(arch, seed, cells, f"{time.process_time() - t:.0f}s", flush=True)
            json.dump(res, open(out, "w"), indent=1)
