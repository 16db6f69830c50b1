"""Run the suite as another CPU would: HDBSCAN's edge sort with ties in a fixed order.

HDBSCAN sorts its spanning tree's edges with numpy's default ``argsort``, which is not
stable; numpy's vectorised sorts order equal weights differently on different CPUs, and so
the detectors' results differ a little between machines (rows.benchmark.CPU_SPREAD).  To
see whether a test or a notebook check depends on this, run the suite with one of the two
folders beside this file first on ``PYTHONPATH``::

    PYTHONPATH=tests/tie_order/stable .venv/bin/python -m pytest
    PYTHONPATH=tests/tie_order/reverse .venv/bin/python -m pytest

Each holds a ``sitecustomize`` that Python imports at start-up in every process (pytest's
workers and the notebooks' kernels too); it replaces, in hdbscan's own module only, numpy's
``argsort`` by a stable one (ties in index order) or one with ties in reverse index order.
A test harness, not part of the toolkit: it reaches into hdbscan's module on purpose.
"""

from __future__ import annotations

import types

import numpy as np


def numpy_with_tie_order(order: str) -> types.ModuleType:
    """numpy, except that ``argsort`` breaks ties in ``order``: 'stable' (index order) or
    'reverse' (reverse index order; 1-D input, as hdbscan's edge weights)."""
    if order not in ("stable", "reverse"):
        raise ValueError(f"order must be 'stable' or 'reverse', got {order!r}")

    def argsort(a, axis=-1, kind=None, order_=None):
        a = np.asarray(a)
        if order == "stable":
            return np.argsort(a, axis=axis, kind="stable")
        return len(a) - 1 - np.argsort(a[::-1], kind="stable")

    class NumpyWithArgsort(types.ModuleType):
        def __getattr__(self, name):
            return getattr(np, name)

    shim = NumpyWithArgsort(f"numpy_argsort_{order}")
    shim.argsort = argsort
    shim.TIE_ORDER = order
    return shim


def install(order: str) -> None:
    """Make ``hdbscan.hdbscan_``'s ``np.argsort`` break ties in ``order`` ('stable' or
    'reverse'); nothing happens when hdbscan is not installed."""
    try:
        import hdbscan.hdbscan_ as module
    except ImportError:
        return
    module.np = numpy_with_tie_order(order)
