"""Ctrl-C and SIGTERM while the `macob` command starts (its imports of numpy, SciPy, numba and
MuJoCo take most of a second), through both entry points, with real processes and signals: one
line, exit code 130 / 143, nothing written, never a traceback. And `import macob` stays light:
its names load on first use and it installs no signal handler."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
import tomllib
from pathlib import Path

import pytest

import macob

REPO = Path(__file__).resolve().parents[1]
SCRIPT = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]["macob"]
TIMEOUT = 120
IMPORT_TIME = "import time:"


def entry_point(entry: str) -> list[str]:
    """The command line of an entry point, with `-X importtime` so the test sees how far the
    imports are. "script" does what the console script pip writes does: import the function
    that [project.scripts] names and exit with what it returns."""
    if entry == "module":
        return [sys.executable, "-X", "importtime", "-m", "macob"]
    module, function = SCRIPT.split(":")
    return [
        sys.executable,
        "-X",
        "importtime",
        "-c",
        f"import sys; from {module} import {function}; sys.exit({function}())",
    ]


def start(entry: str, tmp_path: Path) -> subprocess.Popen:
    """`macob explore` into tmp_path / "t", stdout to tmp_path / "stdout"; killed after TIMEOUT."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])]),
    }
    args = [
        "explore",
        "--arch",
        "RmB",
        "--iterations",
        "20000",
        "--seed",
        "0",
        "--quiet",
        "--out",
        str(tmp_path / "t"),
    ]
    with open(tmp_path / "stdout", "w") as stdout:
        process = subprocess.Popen(
            [*entry_point(entry), *args], env=env, stdout=stdout, stderr=subprocess.PIPE, text=True
        )
    watchdog = threading.Timer(TIMEOUT, process.kill)
    watchdog.start()
    process.watchdog = watchdog
    return process


def wait_imported(process: subprocess.Popen, module: str) -> list[str]:
    """Read the child's stderr until `module` has been imported; the lines read."""
    lines = []
    for line in process.stderr:
        lines.append(line)
        if line.startswith(IMPORT_TIME) and line.rsplit("|", 1)[1].strip() == module:
            return lines
    raise AssertionError(
        f"the command ended (code {process.wait()}) without importing "
        f"{module}: {''.join(lines)[-2000:]}"
    )


def finish(process: subprocess.Popen, read: list[str]) -> tuple[int, list[str]]:
    """Exit code and the stderr lines that are not the import timings; never a traceback."""
    text = "".join(read) + process.stderr.read()
    code = process.wait()
    process.watchdog.cancel()
    lines = [line for line in text.splitlines() if not line.startswith(IMPORT_TIME)]
    assert "Traceback" not in text, "\n".join(lines)[-3000:]
    return code, lines


def written(tmp_path: Path) -> list[str]:
    """What the command wrote: files beside its stdout, and its stdout."""
    names = sorted(path.name for path in tmp_path.iterdir() if path.name != "stdout")
    return names + ["stdout"] * bool((tmp_path / "stdout").read_text())


def starting(signum: int) -> str:
    return (
        f"macob: interrupted by {signal.Signals(signum).name} while starting; nothing was written"
    )


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("entry", ["module", "script"])
def test_a_signal_during_the_imports_is_one_line(tmp_path, entry, signum):
    process = start(entry, tmp_path)
    read = wait_imported(process, "numpy")  # SciPy, numba and MuJoCo are still to come
    process.send_signal(signum)
    assert finish(process, read) == (128 + signum, [starting(signum)])
    assert written(tmp_path) == []


@pytest.mark.parametrize("delay", [0.05, 0.2, 0.5])
@pytest.mark.parametrize("entry", ["module", "script"])
def test_ctrl_c_at_any_moment_of_the_start_is_one_line(tmp_path, entry, delay):
    """Counted from the moment the launcher runs (before it, Python itself is starting)."""
    process = start(entry, tmp_path)
    read = wait_imported(process, "macob.launcher")
    time.sleep(delay)
    process.send_signal(signal.SIGINT)
    code, lines = finish(process, read)
    if code == 0:  # the command was done before the signal
        assert (tmp_path / "t" / "state.json").is_file()
        return
    assert code == 130
    assert len(lines) == 1 and lines[0].startswith("macob: interrupted"), lines
    if lines[0] == starting(signal.SIGINT):
        assert written(tmp_path) == []


def run_fresh(code: str) -> dict:
    """What `code` prints (JSON) in a fresh interpreter that imports macob from this tree."""
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_import_macob_is_light_and_installs_no_signal_handler():
    found = run_fresh("""
        import json, signal, sys
        def handlers():
            return {int(s): repr(signal.getsignal(s)) for s in signal.valid_signals()}
        before = handlers()
        import macob
        heavy = sorted({"numpy", "scipy", "numba", "mujoco", "macob.cli"} & set(sys.modules))
        after_import = handlers()
        for name in macob.__all__:
            getattr(macob, name)
        print(json.dumps({"heavy": heavy, "import": after_import == before,
                          "names": handlers() == before}))
    """)
    assert found == {"heavy": [], "import": True, "names": True}


def test_explore_is_the_function_even_after_its_subpackage_is_imported_first():
    found = run_fresh("""
        import json, sys
        import macob.exploration.lock
        import macob
        from macob import explore
        trial = sys.modules["macob.exploration.trial"]
        print(json.dumps([explore is trial.explore, macob.explore is trial.explore]))
    """)
    assert found == [True, True]


def test_every_public_name_resolves():
    namespace = {}
    exec("from macob import *", namespace)
    assert sorted(set(namespace) - {"__builtins__"}) == sorted(macob.__all__)
    assert set(macob.__all__) <= set(dir(macob))
    assert macob.explore is sys.modules["macob.exploration.trial"].explore
    assert macob.make_env is sys.modules["macob.envs"].make_env
    assert macob.ARCHITECTURES is sys.modules["macob.exploration.architectures"].ARCHITECTURES
    assert macob.dmp is sys.modules["macob.dmp"]  # a submodule, as with any package
    assert not hasattr(macob, "no_such_name")
    with pytest.raises(ImportError, match="no_such_name"):
        exec("from macob import no_such_name", {})


def test_a_signal_where_python_cannot_raise_is_noted_and_prints_nothing():
    """The failure seen once under load: SIGINT handled inside a weakref callback of the import
    machinery printed "Exception ignored in ..." and a traceback before the one line."""
    found = run_fresh("""
        import contextlib, io, json, os, signal, weakref
        from macob.exploration.stop import StopSignals

        class Thing:
            pass

        def callback(ref):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(100_000):  # the handler runs here, inside the callback
                pass

        stop, printed = StopSignals(), io.StringIO()
        with contextlib.redirect_stderr(printed), stop, stop.immediate():
            thing = Thing()
            ref = weakref.ref(thing, callback)
            del thing
            after = "went on"
        print(json.dumps([stop.signum, printed.getvalue(), after]))
    """)
    assert found == [signal.SIGINT, "", "went on"]
