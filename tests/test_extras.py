"""Without the cluster extra (dask, distributed, dask-jobqueue) the local routes work and the
Dask route is one line naming the extra."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Run macob's command line with dask and distributed unimportable (as if not installed).
WITHOUT_DASK = (
    "import sys; sys.modules.update(dask=None, distributed=None); "
    "from macob.cli import main; sys.exit(main(sys.argv[1:]))"
)
STUDY = """
[study]
name = "no-dask"
trials = 1
iterations = 40
checkpoint_every = 20

[evaluation]
goals = 5
models = ["NN"]
checkpoints = [1.0]

[grid]
architectures = ["RmB"]
noise = [0.0]
"""


def _without_dask(*args, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", WITHOUT_DASK, *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )


MISSING = (
    "macob: error: --scheduler (a Dask cluster) needs the 'cluster' extra (dask, "
    "distributed, dask-jobqueue), which is not installed: pip install 'macob[cluster]'\n"
)
CLUSTER = {"dask", "distributed", "dask-jobqueue"}


def _names(requirements: list[str]) -> set[str]:
    """The distribution names of requirement strings ("dask>=2024.1" -> "dask")."""
    return {re.split(r"[<>=!~;\[ ]", r, maxsplit=1)[0].lower() for r in requirements}


def test_only_the_cluster_extra_holds_dask() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert _names(project["dependencies"]) & CLUSTER == set()
    assert _names(project["optional-dependencies"]["cluster"]) == CLUSTER


@pytest.mark.parametrize("tls", [False, True], ids=["plain", "tls"])
def test_the_dask_route_names_the_missing_extra(tmp_path: Path, tls: bool) -> None:
    conditions = tmp_path / "s.toml"
    conditions.write_text(STUDY)
    options = []
    if tls:  # the TLS route reaches distributed.security first (macob.cli)
        for name in ("ca.pem", "cert.pem"):
            (tmp_path / name).write_text("not read: the extra is missing first\n")
        options = ["--tls-ca-file", tmp_path / "ca.pem", "--tls-cert", tmp_path / "cert.pem"]
    done = _without_dask(
        "sweep",
        conditions,
        "--out",
        tmp_path / "out",
        "--scheduler",
        "tcp://127.0.0.1:1",
        *options,
        cwd=tmp_path,
    )
    assert done.returncode == 2
    assert done.stderr == MISSING
    assert not (tmp_path / "out").exists()


def test_the_local_routes_need_no_dask(tmp_path):
    conditions = tmp_path / "s.toml"
    conditions.write_text(STUDY)
    local = _without_dask(
        "sweep", conditions, "--out", tmp_path / "a", "--workers", "1", "--quiet", cwd=tmp_path
    )
    assert local.returncode == 0, local.stderr
    assert "1 of 1 trials finished" in local.stdout
    one = _without_dask("sweep", conditions, "--out", tmp_path / "b", "--trial", "0", cwd=tmp_path)
    assert one.returncode == 0 and one.stdout.startswith("done RmB/noise-0/trial-000"), one.stderr
