"""One thread count for torch, JAX and numba, as training and evaluation processes use them."""

from __future__ import annotations

from drill_env.errors import ParameterError

__all__ = ["configure_threads"]


def configure_threads(threads: int | None) -> int:
    """Give torch, JAX (XLA's CPU client) and numba the same thread count (default 1); returns it.

    Rollouts (numba's batched env step) and updates (torch's gradient steps) alternate,
    and both are small: a [64, 64] network on 1024-sample minibatches and 64 strings.
    ``python -m drill_env bench --suite training`` measures the splits: on an idle
    machine more threads gain a few per cent at most, and with other work on the cores
    (a second run, a test suite) threaded torch and numba collapse to a third of the
    single-threaded rate. One thread each also lets two runs share two cores.

    XLA reads its thread pool size once, when JAX starts, so this sets ``XLA_FLAGS``
    before anything imports JAX; a process that already imported it keeps its pool.
    """
    import os
    import sys

    import numba
    import torch

    n = 1 if threads is None else int(threads)
    if not 1 <= n <= numba.config.NUMBA_NUM_THREADS:
        raise ParameterError("threads", f"{{name}} {n} is out of range: allowed 1..{numba.config.NUMBA_NUM_THREADS}")
    torch.set_num_threads(n)
    numba.set_num_threads(n)
    if "jax" not in sys.modules:
        flags = os.environ.get("XLA_FLAGS", "")
        if "intra_op_parallelism_threads" not in flags:
            eigen = " --xla_cpu_multi_thread_eigen=false" if n == 1 else ""
            os.environ["XLA_FLAGS"] = f"{flags}{eigen} intra_op_parallelism_threads={n}".strip()
    return n
