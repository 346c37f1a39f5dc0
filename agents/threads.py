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

    XLA reads its threading once, when JAX starts, so this sets ``XLA_FLAGS`` before
    anything imports JAX; a process that already imported it keeps its pool. XLA has no
    flag for a pool of N threads: one thread is Eigen's multithreading off (the recipe of
    JAX's issues 743 and 1539), and more than one leaves XLA its own pool, one thread a
    core. (A bare ``intra_op_parallelism_threads=N`` as the whole of ``XLA_FLAGS``, as
    this wrote before, is read as a flag file's name, and JAX aborts at start.)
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
    if n == 1 and "jax" not in sys.modules:
        flags = os.environ.get("XLA_FLAGS", "")
        if "xla_cpu_multi_thread_eigen" not in flags:
            os.environ["XLA_FLAGS"] = (
                f"{flags} --xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1".strip()
            )
    return n
