"""Reductions across the few columns of a long array (a triangle's three corners, a node's k
nearest nodes), column by column.

numpy reduces ``a (m, 3)`` along axis 1 with an inner loop of three, which is several times
slower than three passes down the columns: on 2M triangles, ``a.max(axis=1)`` 91 ms against
34 ms, ``b.all(axis=1)`` 45 ms against 3 ms. The results are the same (the same operations in
the same order).
"""

from __future__ import annotations

import numpy as np


def _across(ufunc, a: np.ndarray) -> np.ndarray:
    out = a[:, 0].copy()
    for k in range(1, a.shape[1]):
        ufunc(out, a[:, k], out=out)
    return out


def row_max(a: np.ndarray) -> np.ndarray:
    """``(m,)``: the largest entry of each row of ``a (m, k)``."""
    return _across(np.maximum, a)


def row_min(a: np.ndarray) -> np.ndarray:
    """``(m,)``: the smallest entry of each row of ``a (m, k)``."""
    return _across(np.minimum, a)


def row_sum(a: np.ndarray) -> np.ndarray:
    """``(m,)``: the sum of each row of ``a (m, k)``, left to right."""
    return _across(np.add, a)


def row_all(a: np.ndarray) -> np.ndarray:
    """``(m,) bool``: rows of ``a (m, k) bool`` that are all True."""
    return _across(np.logical_and, a)


def row_any(a: np.ndarray) -> np.ndarray:
    """``(m,) bool``: rows of ``a (m, k) bool`` with a True."""
    return _across(np.logical_or, a)
