"""Steps 2 and 3 on hand-made sets whose answer is known."""

import numpy as np
import pytest
import shapely

from automesh.core.boundary import boundary_from_rings, chetn
from automesh.core.boundary.chetn import chetn_boundary, rough_boundary, tighten_boundary
from automesh.core.topology import ring_area as signed_area


def ring_coords(xy, ring):
    return [tuple(p) for p in xy[ring].tolist()]


def check_simple_and_covering(xy, ring):
    polygon = shapely.Polygon(xy[ring])
    assert polygon.is_valid, shapely.is_valid_reason(polygon)
    assert shapely.covers(polygon, shapely.points(xy)).all()
    assert signed_area(xy, ring) < 0, "clockwise"
    assert len(set(ring.tolist())) == ring.size


def grid(nx, ny, spacing=1.0):
    gx, gy = np.meshgrid(np.arange(nx) * spacing, np.arange(ny) * spacing)
    return np.column_stack([gx.ravel(), gy.ravel()])


def test_square_grid_boundary_is_the_outer_row_of_nodes():
    xy = grid(6, 5)
    ring = chetn_boundary(xy)
    check_simple_and_covering(xy, ring)
    on_edge = (xy[:, 0] == 0) | (xy[:, 0] == 5) | (xy[:, 1] == 0) | (xy[:, 1] == 4)
    assert set(ring.tolist()) == set(np.flatnonzero(on_edge).tolist())
    # clockwise from the upper left: the first node is the top-left one
    assert tuple(xy[ring[0]]) == (0.0, 4.0)
    assert tuple(xy[ring[1]]) == (1.0, 4.0)


def test_rough_boundary_of_a_diamond_cuts_no_node():
    xy = np.array([[0, 1], [1, 2], [2, 1], [1, 0], [1, 1]], dtype=float)
    ring = rough_boundary(xy)
    # every extreme node is on a side; the corners are synthetic and get cut straight away
    assert ring_coords(xy, ring) == [(1, 2), (2, 1), (1, 0), (0, 1)]


def test_corner_node_is_not_duplicated():
    xy = np.array([[0, 2], [2, 2], [2, 0], [0, 0], [1, 1]], dtype=float)
    ring = rough_boundary(xy)
    assert ring_coords(xy, ring) == [(0, 2), (2, 2), (2, 0), (0, 0)]


def test_node_outside_a_cut_corner_joins_the_boundary():
    # Extremes: left (0, 5), top (5, 10). Node (1, 8) lies outside the cut between them.
    xy = np.array([[0, 5], [5, 10], [10, 5], [5, 0], [1, 8], [5, 5]], dtype=float)
    ring = rough_boundary(xy)
    assert ring_coords(xy, ring)[:2] == [(5, 10), (10, 5)]
    assert (1.0, 8.0) in ring_coords(xy, ring)
    coords = ring_coords(xy, ring)
    assert coords.index((1.0, 8.0)) == len(coords) - 1  # between the left node and the top node


def test_several_nodes_outside_a_cut_the_farthest_joins_first():
    # Outside the upper-left cut from (0, 5) to (5, 10): (1, 7.5) and (2, 8.5) lie on the cut
    # side; (2, 9) is farthest from it and joins; then (1, 7.5) is still outside (0,5)-(2,9).
    xy = np.array([[0, 5], [5, 10], [10, 5], [5, 0], [1, 7.5], [2, 9], [2, 8.5], [5, 5]], dtype=float)
    ring = rough_boundary(xy)
    coords = ring_coords(xy, ring)
    assert (2.0, 9.0) in coords and (1.0, 7.5) in coords
    assert (2.0, 8.5) not in coords  # inside once (2, 9) joined
    check_simple_and_covering(xy, ring)


def test_l_shape_is_tightened_into_the_notch():
    full = grid(11, 11)
    keep = ~((full[:, 0] > 5) & (full[:, 1] > 5))  # the upper-right quarter is empty
    xy = full[keep]
    ring = chetn_boundary(xy)
    check_simple_and_covering(xy, ring)
    polygon = shapely.Polygon(xy[ring])
    notch = shapely.box(6.2, 6.2, 10, 10)
    assert polygon.intersection(notch).area < 1e-9
    assert polygon.area == pytest.approx(100 - 25, abs=1e-9)  # the L itself, not a node more or less


def test_ring_of_points_keeps_every_point_on_the_boundary():
    angles = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    xy = np.column_stack([np.cos(angles), np.sin(angles)]) * 100
    xy = np.vstack([xy, [[0, 0]]])
    ring = chetn_boundary(xy)
    check_simple_and_covering(xy, ring)
    assert set(ring.tolist()) == set(range(40))


def test_failsafe_pulls_a_long_segment_into_a_sparse_bay(monkeypatch):
    # Dense U shape: the top edge across the bay has no node in its 45-degree triangle
    # (the bay is deep), so only the failsafe can shorten it.
    left = grid(3, 30)
    right = grid(3, 30) + [27, 0]
    bottom = grid(30, 3)
    xy = np.unique(np.vstack([left, right, bottom]), axis=0)
    calls = []
    original = chetn._Tightener.failsafe

    def counting(self, *args):
        joined = original(self, *args)
        calls.append(joined)
        return joined

    monkeypatch.setattr(chetn._Tightener, "failsafe", counting)
    ring = chetn_boundary(xy)
    assert any(calls), "the failsafe moved the long segment"
    check_simple_and_covering(xy, ring)
    polygon = shapely.Polygon(xy[ring])
    bay = shapely.box(4, 6, 25, 28)
    assert polygon.intersection(bay).area < 0.05 * bay.area


def test_tightening_never_leaves_a_node_outside(uniform_xyz):
    xy = uniform_xyz[:, :2]
    ring = tighten_boundary(xy, rough_boundary(xy))
    check_simple_and_covering(xy, ring)


def test_boundary_polygon_uses_the_given_coordinates(uniform_xyz):
    xy = uniform_xyz[:, :2] + [500000.0, 4000000.0]
    local = xy - xy.mean(axis=0)
    ring = chetn_boundary(local)
    boundary = boundary_from_rings(xy, [ring])
    assert boundary.polygon.is_valid
    assert shapely.covers(boundary.polygon, shapely.points(xy)).all()
