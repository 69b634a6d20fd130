"""Boundary rings from mesh edges: outer ring, holes, separate pieces and bow-ties."""

import numpy as np

from automesh.core.topology import boundary_edges, boundary_rings, orient_counter_clockwise, ring_area


def grid_mesh(nx, ny, skip=()):
    gx, gy = np.meshgrid(np.arange(nx + 1.0), np.arange(ny + 1.0))
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    tris = []
    for j in range(ny):
        for i in range(nx):
            if (i, j) in skip:
                continue
            a = j * (nx + 1) + i
            b, c, d = a + 1, a + nx + 2, a + nx + 1
            tris += [[a, b, c], [a, c, d]]
    return xy, orient_counter_clockwise(xy, np.array(tris))


def test_square_has_one_clockwise_ring():
    xy, tris = grid_mesh(3, 3)
    rings = boundary_rings(xy, tris)
    assert len(rings) == 1 and len(rings[0]) == 12
    assert ring_area(xy, rings[0]) < 0


def test_hole_is_a_counter_clockwise_ring_after_the_outer_one():
    xy, tris = grid_mesh(5, 5, skip={(2, 2)})
    rings = boundary_rings(xy, tris)
    assert [len(r) for r in rings] == [20, 4]
    assert ring_area(xy, rings[0]) < 0 < ring_area(xy, rings[1])


def test_two_pieces_and_a_bow_tie_give_simple_rings():
    # Two squares touching at one corner (a bow-tie node), plus a separate square.
    xy, tris = grid_mesh(4, 4, skip={(1, 0), (0, 1), (2, 0), (3, 0), (0, 2), (0, 3), (2, 1), (3, 1), (1, 2), (1, 3), (2, 2)})
    rings = boundary_rings(xy, tris)
    for ring in rings:
        assert len(set(ring.tolist())) == ring.size, "each ring visits a node once"
    assert sum(len(r) for r in rings) == len(boundary_edges(tris))


def test_boundary_edges_are_the_edges_of_one_triangle_only_in_their_direction():
    from collections import Counter

    from scipy.spatial import Delaunay

    xy = np.random.default_rng(2).random((400, 2))
    tris = orient_counter_clockwise(xy, Delaunay(xy).simplices)
    tris = tris[np.random.default_rng(3).random(tris.shape[0]) > 0.2]  # holes: inner boundaries too
    directed = [(int(t[k]), int(t[(k + 1) % 3])) for t in tris for k in range(3)]
    count = Counter(tuple(sorted(e)) for e in directed)
    expected = [e for e in directed if count[tuple(sorted(e))] == 1]
    found = boundary_edges(tris)
    assert sorted(map(tuple, found.tolist())) == sorted(expected)


def test_the_kth_of_each_row_is_what_a_partition_gives_for_any_width_and_nan():
    import itertools

    from automesh.core.rows import row_kth

    rng = np.random.default_rng(4)
    for width in range(1, 11):
        zero_one = np.array(list(itertools.product([0.0, 1.0], repeat=width)))  # proves a network sorts
        ties = rng.integers(0, 4, (500, width)).astype(float)
        spread = rng.random((500, width))
        spread[rng.random(spread.shape) < 0.1] = np.inf
        for rows in (zero_one, ties, spread):
            for k in range(width):
                assert np.array_equal(row_kth(rows, k), np.partition(rows, k, axis=1)[:, k])
    with_nan = rng.random((50, 8))
    with_nan[3, 2] = np.nan
    assert np.array_equal(row_kth(with_nan, 4), np.partition(with_nan, 4, axis=1)[:, 4], equal_nan=True)


def test_the_bandwidth_order_from_the_rings_is_the_order_from_every_edge(sample_xyz):
    from automesh.core import generate_mesh
    from automesh.core.topology import bandwidth_order

    mesh = generate_mesh(sample_xyz)
    assert len(mesh.rings) > 1, "islands: hole rings too"
    n = mesh.nodes.shape[0]
    shuffled = np.random.default_rng(0).permutation(n)
    for canonical in (None, shuffled):
        assert np.array_equal(bandwidth_order(mesh.triangles, n, canonical, rings=mesh.rings),
                              bandwidth_order(mesh.triangles, n, canonical))
    bow_tie = np.array([[0, 1, 2], [2, 3, 4]])  # two elements touching at node 2: two rings
    rings = boundary_rings(np.array([[0, 0], [1, 0], [1, 1], [2, 1], [2, 2.0]]), bow_tie)
    assert len(rings) == 2
    assert np.array_equal(bandwidth_order(bow_tie, 5, rings=rings), bandwidth_order(bow_tie, 5))
