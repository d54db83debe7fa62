"""Keep BLAS single-threaded where many small or medium products run back to back."""

from __future__ import annotations

import functools
from contextlib import AbstractContextManager
from typing import Any

from threadpoolctl import ThreadpoolController

__all__ = ["one_blas_thread"]


@functools.cache
def _controller() -> ThreadpoolController:
    """The process's thread-pool controller, made at first use (when the BLAS libraries are
    loaded)."""
    return ThreadpoolController()


def one_blas_thread() -> AbstractContextManager[Any]:
    """Context that limits BLAS to one thread for its duration.

    The L-BFGS-B driver makes thousands of tiny BLAS calls and the k-NN scan medium ones; a
    multi-threaded OpenBLAS wakes its threads for some of them, which on a busy machine costs
    more than the products (docs/design.md). The limit is process-wide while it lasts and
    restored afterwards.
    """
    return _controller().limit(limits=1, user_api="blas")
