"""The `macob` command's entry point (the console script and `python -m macob`).

It imports the command (`macob.cli`: numpy, SciPy, numba, MuJoCo, most of a second) inside
`main`, so that Ctrl-C (SIGINT) or SIGTERM during those imports ends like every other interrupt
of the command: one line on stderr, exit code 130 (SIGINT) or 143 (SIGTERM), nothing written.
A library may turn the interrupt into another error (numpy: an ImportError) or swallow it; the
signal is noted, so either way the command stops in that one line. Once the command runs, the
handlers are back to what they were. This module and `import macob` load nothing heavy, so
nearly all of the start-up is covered.
"""

import signal
import sys

from macob.exploration.stop import StopSignals


def main() -> int:
    """Run the `macob` command on sys.argv[1:]; its exit code."""
    stop = StopSignals()
    try:
        with stop, stop.immediate():
            from macob.cli import main as command  # lazy: the imports a signal may interrupt
    except KeyboardInterrupt as interrupt:  # Stopped, or Ctrl-C as the handlers are put back
        signum = getattr(interrupt, "signum", signal.SIGINT)
    except Exception:  # an import the signal broke (numpy makes it an ImportError)
        if stop.signum is None:
            raise
        signum = stop.signum
    else:
        if stop.signum is None:
            return command()
        signum = stop.signum
    print(
        f"macob: interrupted by {signal.Signals(signum).name} while starting; nothing was written",
        file=sys.stderr,
    )
    return 128 + signum
