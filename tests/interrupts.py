"""A Ctrl-C at a chosen movement, for the tests that interrupt a trial and resume it."""

from __future__ import annotations


def interrupt_at(env, movement: int, monkeypatch) -> None:
    """Make env.execute raise KeyboardInterrupt at its `movement`-th call (1-based), as a Ctrl-C
    during that movement would."""
    calls, execute = {"n": 0}, env.execute

    def interrupted(m):
        calls["n"] += 1
        if calls["n"] == movement:
            raise KeyboardInterrupt
        return execute(m)

    monkeypatch.setattr(env, "execute", interrupted)
