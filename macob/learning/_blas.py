"""Keep BLAS single-threaded where many small or medium products run back to back."""

from __future__ import annotations

import functools
from contextlib import AbstractContextManager
from typing import Any

from threadpoolctl import ThreadpoolController

__all__ = ["blas_kernels", "one_blas_thread"]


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


def blas_kernels() -> str:
    """The BLAS libraries numpy and scipy run on, each as "api version architecture" (e.g.
    "openblas 0.3.31 Haswell"), joined by " / ": OpenBLAS picks its kernels by processor (or by
    `OPENBLAS_CORETYPE`), and kernels differ in rounding, so results built on BLAS products (the
    LWLR regressions) are bit-reproducible only on the same kernels (docs/design.md)."""
    keys = ("internal_api", "version", "architecture")
    found = sorted(
        {
            " ".join(str(info[key]) for key in keys if info.get(key))
            for info in ThreadpoolController().info()
            if info.get("user_api") == "blas"
        }
    )
    return " / ".join(found) or "unknown"
