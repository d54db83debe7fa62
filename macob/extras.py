"""Optional dependencies: a route that needs an extra which is not installed is one line naming it.

pip install 'macob[cluster]'    dask, distributed, dask-jobqueue: `macob sweep --scheduler`
"""

from __future__ import annotations

EXTRAS = {"cluster": "dask, distributed, dask-jobqueue"}


class MissingExtra(RuntimeError):
    """A route was used without the extra that holds its dependencies."""

    def __init__(self, extra: str, route: str) -> None:
        super().__init__(
            f"{route} needs the {extra!r} extra ({EXTRAS[extra]}), which is not "
            f"installed: pip install 'macob[{extra}]'"
        )
