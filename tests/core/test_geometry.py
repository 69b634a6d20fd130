"""The boundary helpers: segment touching and the edge grid."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from automesh.core.boundary.geometry import EdgeGrid, overlap_at_shared_end, segments_touch

coordinate = st.floats(-500, 500, allow_nan=False, allow_infinity=False)


@given(ax=coordinate, ay=coordinate, bx=coordinate, by=coordinate, t=st.floats(0, 1))
def test_every_point_of_a_segment_lies_in_a_covered_cell(ax, ay, bx, by, t):
    grid = EdgeGrid(7.0, (-500.0, -500.0))
    grid.add(1, (ax, ay), (bx, by))
    px, py = ax + t * (bx - ax), ay + t * (by - ay)
    cell = (math.floor((px + 500) / 7.0), math.floor((py + 500) / 7.0))
    assert 1 in grid.cells.get(cell, set())
    assert 1 in grid.near((px, py), (px, py))
    grid.remove(1, (ax, ay), (bx, by))
    assert not grid.cells


def test_touching_segments():
    assert segments_touch((0, 0), (2, 2), (0, 2), (2, 0))       # crossing
    assert segments_touch((0, 0), (2, 0), (1, 0), (1, 5))       # T
    assert segments_touch((0, 0), (2, 0), (1, 0), (3, 0))       # collinear overlap
    assert not segments_touch((0, 0), (1, 0), (2, 0), (3, 0))   # collinear apart
    assert not segments_touch((0, 0), (1, 1), (0, 1), (-1, 2))
    assert overlap_at_shared_end((0, 0), (2, 0), (1, 0))
    assert not overlap_at_shared_end((0, 0), (2, 0), (-1, 0))
    assert not overlap_at_shared_end((0, 0), (2, 0), (1, 1))


def test_grid_near_finds_long_edges_far_from_their_ends():
    grid = EdgeGrid(1.0, (0.0, 0.0))
    grid.add(5, (0.0, 0.0), (100.0, 37.0))
    x = 63.0
    y = 37.0 * x / 100.0
    assert 5 in grid.near((x - 0.1, y + 0.1), (x + 0.1, y - 0.1))
    assert 5 not in grid.near((10.0, 30.0), (11.0, 31.0))
    assert np.isfinite(y)
