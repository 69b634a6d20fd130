"""Step 1: validation and the nodes set aside with a reason."""

import numpy as np
import pytest

from automesh.core import scatter as sc
from automesh.core.scatter import read_scatter_set


def test_valid_set_keeps_everything():
    xyz = np.array([[0, 0, 1], [1, 0, 2], [0, 1, 3], [1, 1, 4]], dtype=float)
    s = read_scatter_set(xyz, crs="EPSG:32618")
    assert s.usable.tolist() == [0, 1, 2, 3]
    assert s.dropped.size == 0
    assert s.crs == "EPSG:32618"


def test_duplicates_and_missing_depth_are_dropped_with_reasons():
    xyz = np.array([[0, 0, 1], [1, 0, 2], [0, 0, 5], [0, 1, np.nan], [0, 1, 3], [2, 2, np.inf], [1, 0, 2]])
    s = read_scatter_set(xyz)
    assert s.usable.tolist() == [0, 1, 4]
    assert dict(zip(s.dropped.tolist(), s.dropped_reasons)) == {
        2: sc.DUPLICATE, 3: sc.NO_DEPTH, 5: sc.NO_DEPTH, 6: sc.DUPLICATE,
    }
    assert s.usable.size + s.dropped.size == xyz.shape[0]


def test_negative_zero_is_the_same_position():
    xyz = np.array([[0.0, 0, 1], [-0.0, 0, 2], [1, 0, 1], [0, 1, 1]])
    s = read_scatter_set(xyz)
    assert s.dropped.tolist() == [1]


@pytest.mark.parametrize("layout", ["grid", "random"])
def test_the_first_of_every_repeated_position_is_kept_on_a_grid_and_at_random(layout):
    rng = np.random.default_rng(7)
    if layout == "grid":  # coordinates with long runs of zero bits, many sharing an x or a y
        gx, gy = np.meshgrid(500000.0 + 8.0 * np.arange(300), 4e6 + 8.0 * np.arange(200))
        xy = np.column_stack([gx.ravel(), gy.ravel()])
    else:
        xy = rng.random((60000, 2)) * 1000.0
    xy = np.vstack([xy, xy[rng.integers(0, len(xy), 9000)]])[rng.permutation(len(xy) + 9000)]
    candidates = np.flatnonzero(rng.random(len(xy)) < 0.9)
    kept, duplicates = sc.first_of_duplicates(xy, candidates)
    _, first = np.unique(xy[candidates], axis=0, return_index=True)
    assert np.array_equal(kept, np.sort(candidates[first]))
    assert np.array_equal(np.sort(np.concatenate([kept, duplicates])), candidates)


@pytest.mark.parametrize(
    "xyz, words",
    [
        (np.zeros((0, 3)), "empty"),
        (np.zeros((5, 2)), "(n, 3)"),
        (np.zeros((3, 3, 1)), "(n, 3)"),
        ([["a", "b", "c"]], "numbers"),
        ([[0, 0, 1], [1, 1, 1]], "at least three"),
        ([[0, 0, 1], [0, 0, 2], [0, 0, 3]], "at least three"),
        ([[0, 0, 1], [1, 1, 1], [2, 2, 1], [3, 3, 1]], "one straight line"),
        ([[0, 0, 1], [1, 0, 1], [np.nan, 1, 1]], "non-finite x or y"),
        ([[0, 0, 1], [1, 0, 1], [np.inf, 1, 1]], "non-finite x or y"),
        ([[0, 0, 1], [1, 0, 1], [1e300, 1, 1]], "not map coordinates"),
        ([[0, 0, np.nan], [1, 0, np.nan], [0, 1, np.nan]], "no node has a depth"),
    ],
)
def test_bad_input_says_what_to_do(xyz, words):
    with pytest.raises(ValueError) as error:
        read_scatter_set(xyz)
    assert words in str(error.value)


def test_nearly_collinear_but_spread_is_accepted():
    xyz = np.array([[0, 0, 1], [1000, 0, 1], [500, 1e-3, 1]])
    assert read_scatter_set(xyz).usable.size == 3


def test_input_array_is_not_modified():
    xyz = np.array([[0, 0, 1], [1, 0, 2], [0, 0, 5], [0, 1, 3]], dtype=float)
    before = xyz.copy()
    read_scatter_set(xyz)
    np.testing.assert_array_equal(xyz, before)
