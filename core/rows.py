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


def row_kth(a: np.ndarray, k: int) -> np.ndarray:
    """``(m,)``: the ``k``-th smallest entry (0-based) of each row of ``a (m, c)``, as
    ``np.partition(a, k, axis=1)[:, k]``, by Batcher's sorting network down the columns (for
    the eight nearest nodes of a million, 35 ms against 190-300 ms); an array with a NaN goes
    to np.partition, which sorts it last."""
    if a.shape[0] == 0 or np.isnan(a).any():
        return np.partition(a, k, axis=1)[:, k]
    width = 1 << max(a.shape[1] - 1, 0).bit_length()
    columns = [np.ascontiguousarray(a[:, j]) for j in range(a.shape[1])]
    columns += [np.full(a.shape[0], np.inf)] * (width - a.shape[1])
    for i, j in _sorting_network(width):
        low = np.minimum(columns[i], columns[j])
        columns[j] = np.maximum(columns[i], columns[j])
        columns[i] = low
    return columns[k]


def _sorting_network(width: int) -> list:
    """Batcher's odd-even merge sort for ``width`` (a power of two) columns: ``(i, j)`` pairs,
    ``i < j``, whose min goes to ``i`` and max to ``j``."""
    pairs: list = []

    def merge(low: int, high: int, step: int) -> None:
        double = 2 * step
        if double < high - low:
            merge(low, high, double)
            merge(low + step, high, double)
            pairs.extend((i, i + step) for i in range(low + step, high - step, double))
        else:
            pairs.append((low, low + step))

    def sort(low: int, high: int) -> None:
        if high - low >= 1:
            middle = low + (high - low) // 2
            sort(low, middle)
            sort(middle + 1, high)
            merge(low, high, 1)

    sort(0, width - 1)
    return pairs
