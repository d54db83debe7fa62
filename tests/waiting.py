"""Waiting in tests for what another process does: poll a predicate until it holds."""

import time


def wait_for(predicate, timeout: float, what: str, poll: float = 0.02):
    """The first true value of predicate(), polled every `poll` seconds; TimeoutError naming
    `what` after `timeout` seconds."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        found = predicate()
        if found:
            return found
        time.sleep(poll)
    raise TimeoutError(f"timed out waiting for {what}")
