"""``numpy.linalg.lstsq(a, b, rcond=None)[0]`` with less Python around LAPACK (speed).

numpy's ``lstsq`` is LAPACK's ``dgelsd`` (SVD least squares) behind about 6 us of Python
(array wrapping, type resolution, an ``errstate`` context, the ``rcond`` default, the
residuals and singular values nobody here reads).  The row detectors solve about 100 small
systems per curved frame (RANSAC's minimal samples: 2x2 and 3x3), so that wrapper costs
more than the solve.  :func:`lstsq` calls the same driver through SciPy's documented
low-level wrapper ``scipy.linalg.lapack.dgelsd`` (2-3 us), with numpy's ``rcond`` default
(machine epsilon times ``max(m, n)``) and LAPACK's optimal workspace as numpy asks for it.

Whether the two LAPACK builds (numpy's and SciPy's bundled OpenBLAS) return the same bits
is a property of the installed builds, not a guarantee: ``tests/test_rows_speed.py`` checks
it on thousands of random and Vandermonde systems of the shapes used here, and every
crbd-dev ``.tmg`` file was compared byte for byte (docs/rows.md, section "speed5").
"""

from __future__ import annotations

import numpy as np

# (m, n) -> (lwork, liwork) from LAPACK's workspace query, as numpy's lstsq makes it; at most
# _WORKSPACE_SIZES shapes are kept (m follows the inlier counts, so a long video would keep
# adding shapes), later ones are queried each time
_WORKSPACE: dict[tuple[int, int], tuple[int, int]] = {}
_WORKSPACE_SIZES = 4096
_EPS = float(np.finfo(np.float64).eps)
_LAPACK: tuple | None = None  # (dgelsd, dgelsd_lwork), imported on first use


def lstsq(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least-squares solution of ``a x = b``: ``numpy.linalg.lstsq(a, b, rcond=None)[0]``.

    Other shapes or dtypes, and a failed LAPACK call, go through ``numpy.linalg.lstsq``
    itself (so its errors are raised unchanged).

    Parameters
    ----------
    a : numpy.ndarray
        (m, n) float64 design; the fast path needs m >= n.
    b : numpy.ndarray
        (m,) float64 right-hand side.

    Returns
    -------
    numpy.ndarray
        The (n,) solution.

    Raises
    ------
    numpy.linalg.LinAlgError
        As ``numpy.linalg.lstsq`` raises it (e.g. when the SVD does not converge).
    """
    if (a.ndim != 2 or b.ndim != 1 or a.dtype != np.float64 or b.dtype != np.float64
            or a.shape[0] < a.shape[1] or a.shape[0] != b.shape[0] or a.shape[1] == 0):
        return np.linalg.lstsq(a, b, rcond=None)[0]
    dgelsd, dgelsd_lwork = _LAPACK or _load_lapack()
    m, n = a.shape
    sizes = _WORKSPACE.get((m, n))
    if sizes is None:
        work, iwork, info = dgelsd_lwork(m, n, 1)
        if info != 0:
            return np.linalg.lstsq(a, b, rcond=None)[0]
        sizes = (int(work), int(iwork))
        if len(_WORKSPACE) < _WORKSPACE_SIZES:
            _WORKSPACE[m, n] = sizes
    x, _, _, info = dgelsd(a, b, sizes[0], sizes[1], cond=_EPS * m)
    if info != 0:  # (SVD did not converge, or bad input: numpy's own error)
        return np.linalg.lstsq(a, b, rcond=None)[0]
    return x[:n] if m > n else x


def _load_lapack() -> tuple:
    """SciPy's ``dgelsd`` and its workspace query, imported once (threads racing here
    store the same pair)."""
    global _LAPACK
    from scipy.linalg.lapack import dgelsd, dgelsd_lwork

    _LAPACK = (dgelsd, dgelsd_lwork)
    return _LAPACK
