"""The Mesh: compaction, renumbering, quality, and the constructor from a user's triangles."""

import numpy as np
import pytest

from automesh.core import Mesh, generate_mesh, mesh_from_corners
from automesh.core.topology import boundary_rings, signed_areas


def square_corners():
    """Two triangles of a 10 m square, the second clockwise, as corner coordinates (z = depth)."""
    a, b, c, d = (0.0, 0.0, 1.0), (10.0, 0.0, 2.0), (10.0, 10.0, 3.0), (0.0, 10.0, 4.0)
    return np.array([[a, b, c], [a, d, c]])


def test_compaction_keeps_used_nodes_in_input_order_and_remaps_rings(sample_xyz):
    xyz = np.vstack([sample_xyz, sample_xyz[:3]])  # three duplicates, dropped
    mesh = generate_mesh(xyz, numbering="input")
    assert np.all(np.diff(mesh.node_rows) > 0), "input order"
    np.testing.assert_array_equal(mesh.nodes, xyz[mesh.node_rows])
    assert mesh.triangles.max() == mesh.nodes.shape[0] - 1
    assert sorted(mesh.dropped_rows.tolist()) == [len(sample_xyz), len(sample_xyz) + 1, len(sample_xyz) + 2]
    assert [r.tolist() for r in mesh.rings] == [r.tolist() for r in boundary_rings(mesh.nodes[:, :2], mesh.triangles)]
    assert set(mesh.boundary_nodes.tolist()) == set(np.concatenate(mesh.rings).tolist()), "all rings, not the first"
    assert len(mesh.rings) > 1


def test_quality_is_computed_once():
    mesh, _ = mesh_from_corners(square_corners())
    assert mesh.quality is mesh.quality
    np.testing.assert_allclose(mesh.quality["area"], [50.0, 50.0])
    np.testing.assert_allclose(mesh.quality["min_angle"], [45.0, 45.0])


def test_renumbered_is_the_same_mesh(sample_xyz):
    mesh = generate_mesh(sample_xyz)
    order = np.random.default_rng(3).permutation(mesh.nodes.shape[0])
    again = mesh.renumbered(order)
    np.testing.assert_array_equal(again.nodes, mesh.nodes[order])
    np.testing.assert_array_equal(again.nodes[again.triangles], mesh.nodes[mesh.triangles])
    np.testing.assert_array_equal(again.node_rows, mesh.node_rows[order])
    for old, new in zip(mesh.rings, again.rings):
        rotated = np.roll(again.nodes[new], -int(np.flatnonzero((again.nodes[new] == mesh.nodes[old[0]]).all(axis=1))[0]),
                          axis=0)
        np.testing.assert_array_equal(rotated, mesh.nodes[old], "the same ring, from another start")


def test_corners_without_ids_become_distinct_nodes_counter_clockwise():
    corners = square_corners()
    before = corners.copy()
    mesh, notes = mesh_from_corners(corners, default_material=4, crs="EPSG:32618")
    np.testing.assert_array_equal(corners, before, "the input is left as it is")
    assert mesh.nodes.shape == (4, 3) and mesh.triangles.shape == (2, 3)
    assert (signed_areas(mesh.nodes[:, :2], mesh.triangles) > 0).all()
    assert notes == ["1 clockwise triangles turned counter-clockwise"]
    assert mesh.materials.tolist() == [4, 4] and mesh.crs == "EPSG:32618"
    assert len(mesh.rings) == 1 and mesh.rings[0].size == 4


def test_corner_ids_with_gaps_are_renumbered_and_materials_kept():
    corners = square_corners()
    ids = np.array([[10, 20, 30], [10, 40, 30]])
    mesh, notes = mesh_from_corners(corners, ids, np.array([2.0, np.nan]), default_material=7)
    assert "node ids renumbered 1..4 (the layer's ids had gaps)" in notes
    np.testing.assert_array_equal(mesh.nodes[:, :2], [[0, 0], [10, 0], [10, 10], [0, 10]])
    assert mesh.materials.tolist() == [2, 7]


@pytest.mark.parametrize("change, words", [
    (lambda c, i: (c, np.array([[1, 2, 3], [1, 4, 2]])), "two positions"),
    (lambda c, i: (c * [1, 1, np.nan], None), "no Z"),
    (lambda c, i: (np.zeros((0, 3, 3)), None), "no triangles"),
])
def test_bad_corners_say_what_to_fix(change, words):
    corners, ids = change(square_corners(), None)
    with pytest.raises(ValueError, match=words):
        mesh_from_corners(corners, ids)


def test_bed_elevation_follows_the_depth_convention():
    nodes = np.array([[0.0, 0, 2], [1, 0, 3], [0, 1, -1]])
    triangles = np.array([[0, 1, 2]])
    depth = Mesh(nodes=nodes, triangles=triangles, materials=np.ones(1, np.int64), rings=())
    elevation = Mesh(nodes=nodes, triangles=triangles, materials=np.ones(1, np.int64), rings=(), z_is_depth=False)
    np.testing.assert_array_equal(depth.bed_elevation, [-2, -3, 1])
    np.testing.assert_array_equal(elevation.bed_elevation, [2, 3, -1])


def test_numbering_for_bandwidth_is_within_twice_rcm_whatever_the_row_order(sample_xyz):
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    from automesh.core.topology import bandwidth

    shuffled = sample_xyz[np.random.default_rng(5).permutation(sample_xyz.shape[0])]
    as_input = generate_mesh(shuffled, numbering="input")
    numbered = generate_mesh(shuffled)
    assert triangle_set(numbered) == triangle_set(as_input)
    t = as_input.triangles
    graph = coo_matrix((np.ones(t.size * 2), (t[:, [0, 1, 2, 1, 2, 0]].ravel(), t[:, [1, 2, 0, 0, 1, 2]].ravel()))).tocsr()
    order = reverse_cuthill_mckee(graph, symmetric_mode=True)
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    rcm = bandwidth(rank[t])
    assert bandwidth(numbered.triangles) <= 2 * rcm
    assert bandwidth(as_input.triangles) > 20 * rcm, "shuffled rows: the input order is hopeless for AdH"
    again = generate_mesh(sample_xyz)
    np.testing.assert_array_equal(again.nodes, numbered.nodes, "the numbering depends on the mesh, not the row order")


def triangle_set(mesh):
    return {tuple(sorted(map(tuple, mesh.nodes[t, :2].tolist()))) for t in mesh.triangles}
