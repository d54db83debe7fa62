"""Every shell block of README.md and docs/**/*.md that can run on one machine runs as written.

The runnable blocks of one file run in order, as one bash script (`set -euo pipefail`), in a fresh
working directory holding the checkout's `experiments/` and `scripts/` and the shortened studies
`short/*.toml` (tests/docblocks.py), with `macob` meaning this checkout's `python -m macob` (the
README: "`python -m macob ...` is the same command"). A block is changed only as its docs-test
marker says (tests/docblocks.py). A block that cannot run here is in `NOT_HERE` with the reason;
the SLURM blocks run in tests/test_slurm.py.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from docblocks import DOCS, ROOT, blocks, workspace
from test_docs import rendering_available

# (file, the block's first command) -> why it is not run by this test
NOT_HERE = {
    (
        "README.md",
        "python3.11 -m venv .venv && .venv/bin/pip install . && .venv/bin/macob sweep "
        "experiments/quick.toml --out runs/quick --workers 2 && .venv/bin/macob report "
        "runs/quick",
    ): "a fresh venv installed from the package index, then the 8-minute quick study: timed by "
    "hand on a fresh clone (the README gives the times); study.md's blocks run the same "
    "sweep and report on a shortened copy",
    (
        "README.md",
        "python3.11 -m venv .venv && .venv/bin/pip install '.[test]' && .venv/bin/"
        "python -m pytest -q",
    ): "the test suite itself: .ci/run runs exactly this command",
    (
        "docs/rl.md",
        "pip install '.[rl]'               # from a checkout: macob + gymnasium "
        "(dm_control and dm_env come with macob)",
    ): "an install into the running environment; .ci/run installs the "
    "extras ('.[test]' holds rl's gymnasium and the cluster extra)",
    (
        "docs/results/quick/README.md",
        "cp runs/quick/*.csv docs/results/quick/",
    ): "copies a finished quick run's tables into the checkout; tests/test_results_docs.py "
    "checks the copy against quick.md",
    (
        "docs/study.md",
        "pip install '.[cluster]'          # from a checkout of macob",
    ): "an install into the running environment; .ci/run installs the "
    "cluster extra ('.[test]' holds it)",
}


def _key(block) -> tuple[str, str]:
    return str(block.path.relative_to(ROOT)), block.first


def _runnable(path: Path):
    return [b for b in blocks(path) if b.mode == "run" and _key(b) not in NOT_HERE]


def test_every_block_not_run_here_is_listed_and_exists():
    found = {_key(b) for path in DOCS for b in blocks(path)}
    assert set(NOT_HERE) <= found, f"listed but gone: {set(NOT_HERE) - found}"
    assert any(b.mode == "slurm" for b in blocks(ROOT / "docs" / "study.md"))


@pytest.mark.parametrize("path", DOCS, ids=[str(p.relative_to(ROOT)) for p in DOCS])
def test_shell_blocks_run(path, tmp_path):
    runnable = _runnable(path)
    if not runnable:
        pytest.skip(f"no shell block of {path.name} runs on one machine")
    renders = [b.where for b in runnable if "render" in b.code]
    if renders and not rendering_available():
        pytest.skip(f"no headless OpenGL here, and {renders[0]} renders")
    work = workspace(tmp_path / "cwd")
    python = shlex.quote(sys.executable)
    script = "\n".join(
        [
            "set -euo pipefail",
            f'macob() {{ {python} -m macob "$@"; }}',
            *(f"# --- {b.where}\n{b.code}" for b in runnable),
        ]
    )
    env = {
        **os.environ,
        "MPLBACKEND": "Agg",
        "HOME": str(tmp_path / "home"),
        "PATH": os.pathsep.join([str(Path(sys.executable).parent), os.environ["PATH"]]),
        "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]),
    }
    (tmp_path / "home").mkdir()
    done = subprocess.run(
        ["bash", "-c", script], cwd=work, env=env, capture_output=True, text=True, timeout=900
    )
    assert done.returncode == 0, (
        f"the shell blocks of {path.name} fail (blocks at "
        f"{', '.join(b.where for b in runnable)}):\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
    )


def test_ci_runs_the_readme_test_command_as_written():
    readme = [b.first for b in blocks(ROOT / "README.md") if "pytest" in b.first]
    ci = (ROOT / ".ci" / "run").read_text()
    assert len(readme) == 1 and f'"{readme[0]}"' in ci
