"""Keep BLAS single-threaded where many small or medium products run back to back."""

from __future__ import annotations

from threadpoolctl import ThreadpoolController

_controller = None  # made at first use, when the BLAS libraries are loaded


def one_blas_thread():
    """Context that limits BLAS to one thread for its duration.

    The L-BFGS-B driver makes thousands of tiny BLAS calls and the k-NN scan medium ones; a
    multi-threaded OpenBLAS wakes its threads for some of them, which on a busy machine costs
    more than the products (docs/design.md). The limit is process-wide while it lasts and
    restored afterwards.
    """
    global _controller
    if _controller is None:
        _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")
