"""Steps 4 to 6 and generate_mesh as a whole."""

import numpy as np
import pytest
import shapely

from automesh.core import find_boundary, generate_mesh, mesh_within_boundary, triangulate
from automesh.core import scatter as sc
from automesh.core.filtering import filter_elements
from automesh.core.mesh import element_materials, triangle_quality
from automesh.core.progress import Cancelled, Progress
from automesh.core.topology import boundary_rings, signed_areas

from ..conftest import random_xyz


def assert_valid_mesh(mesh, xyz):
    """The invariants of a Mesh made from the input ``xyz (n, 3)``."""
    xy = mesh.nodes[:, :2]
    areas = signed_areas(xy - xy.mean(axis=0), mesh.triangles)
    assert (areas > 0).all(), "counter-clockwise, no zero area"
    assert np.array_equal(mesh.element_ids, np.arange(1, mesh.triangles.shape[0] + 1))
    assert (mesh.materials >= 1).all()
    assert np.array_equal(np.unique(mesh.triangles), np.arange(mesh.nodes.shape[0])), "every node in an element"
    np.testing.assert_array_equal(mesh.nodes, xyz[mesh.node_rows], "nodes are the input rows they came from")
    assert not np.isin(mesh.dropped_rows, mesh.node_rows).any(), "a dropped node is not in an element"
    assert mesh.nodes.shape[0] + mesh.dropped_rows.size == xyz.shape[0], "every node accounted for"
    np.testing.assert_array_equal(mesh.dropped_xyz, xyz[mesh.dropped_rows])
    assert len(mesh.dropped_reasons) == mesh.dropped_rows.size
    assert set(mesh.dropped_reasons) <= set(sc.DROP_REASONS)
    rings = boundary_rings(xy, mesh.triangles)
    assert [r.tolist() for r in mesh.rings] == [r.tolist() for r in rings], "rings of the mesh's own edges"
    # no two triangles overlap: their areas add up to the area of their union
    union = shapely.union_all(shapely.polygons(xy[mesh.triangles]))
    assert union.area == pytest.approx(areas.sum(), rel=1e-9)


def test_uniform_set_meshes_every_node_with_the_centroid_filter(uniform_xyz):
    before = uniform_xyz.copy()
    mesh = generate_mesh(uniform_xyz, numbering="input")
    assert_valid_mesh(mesh, uniform_xyz)
    assert mesh.dropped_rows.size == 0
    assert mesh.boundary.is_valid
    assert np.array_equal(mesh.nodes, uniform_xyz)
    np.testing.assert_array_equal(uniform_xyz, before, "the core leaves its input as it is")


def test_paper_filter_never_keeps_an_element_of_three_boundary_nodes(uniform_xyz):
    mesh = generate_mesh(uniform_xyz, filter="boundary-nodes")
    assert_valid_mesh(mesh, uniform_xyz)
    traced = np.zeros(len(uniform_xyz), bool)
    traced[np.concatenate(find_boundary(uniform_xyz).rings)] = True
    assert not traced[mesh.node_rows][mesh.triangles].all(axis=1).any()


def test_paper_filter_drops_nodes_on_sparse_sets_and_says_why():
    # The paper: "lower-density scatter sets displayed a tendency to drop a small number of nodes".
    sets = [random_xyz(64, seed=s) for s in range(10)]
    meshes = [generate_mesh(xyz, filter="boundary-nodes") for xyz in sets]
    assert sum(m.dropped_rows.size for m in meshes) > 0
    for mesh, xyz in zip(meshes, sets):
        assert_valid_mesh(mesh, xyz)
        assert set(mesh.dropped_reasons) <= {sc.NO_ELEMENT}


def test_centroid_filter_removes_webbing_across_a_bay(sample_xyz):
    mesh = generate_mesh(sample_xyz)
    assert_valid_mesh(mesh, sample_xyz)
    centroids = mesh.nodes[mesh.triangles, :2].mean(axis=1)
    assert shapely.contains_xy(mesh.boundary, centroids[:, 0], centroids[:, 1]).all()
    # the land between sea and basin (y 60..300, away from the inlet) is not meshed
    land = shapely.box(-1500, 80, -200, 280)
    triangles = shapely.polygons(mesh.nodes[mesh.triangles, :2])
    assert shapely.area(shapely.intersection(triangles, land)).sum() < 0.02 * land.area


def test_dropped_nodes_keep_input_positions():
    xyz = random_xyz(300, seed=3)
    xyz = np.vstack([xyz, xyz[:5]])
    xyz[10, 2] = np.nan
    mesh = generate_mesh(xyz)
    assert_valid_mesh(mesh, xyz)
    reasons = dict(zip(mesh.dropped_rows.tolist(), mesh.dropped_reasons))
    assert reasons[10] == sc.NO_DEPTH
    assert all(reasons[i] == sc.DUPLICATE for i in range(300, 305))


def test_same_input_same_mesh(uniform_xyz):
    a = generate_mesh(uniform_xyz)
    b = generate_mesh(uniform_xyz.copy())
    np.testing.assert_array_equal(a.triangles, b.triangles)
    np.testing.assert_array_equal(a.boundary_nodes, b.boundary_nodes)


def test_huge_offsets_give_the_same_mesh(uniform_xyz):
    shifted = uniform_xyz + [600000.0, 4500000.0, 0.0]
    a = generate_mesh(uniform_xyz)
    b = generate_mesh(shifted)
    np.testing.assert_array_equal(a.boundary_nodes, b.boundary_nodes)
    assert a.triangles.shape == b.triangles.shape


def test_triangulate_accounts_for_every_point():
    xy = random_xyz(500, seed=11)[:, :2]
    result = triangulate(xy)
    used = np.unique(result.triangles)
    assert used.size + result.left_out.size + result.degenerate.size == xy.shape[0]


def test_grid_points_triangulate_without_zero_area_elements():
    gx, gy = np.meshgrid(np.arange(30.0), np.arange(20.0))
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    result = triangulate(xy)
    assert result.triangles.shape[0] == 2 * 29 * 19
    assert (signed_areas(xy, result.triangles) > 0).all()


def test_filter_rejects_unknown_rule_and_missing_inputs(uniform_xyz):
    triangles = triangulate(uniform_xyz[:, :2]).triangles
    with pytest.raises(ValueError, match="unknown filter"):
        filter_elements(uniform_xyz[:, :2], triangles, rule="nope")
    with pytest.raises(ValueError, match="needs the boundary polygon"):
        filter_elements(uniform_xyz[:, :2], triangles, rule="centroid")


@pytest.mark.parametrize("kwargs, words", [
    ({"filter": "webbing"}, "unknown filter"),
    ({"boundary_method": "magic"}, "unknown boundary method"),
    ({"material": 0}, "material must be an integer of at least 1"),
    ({"material": 1.5}, "material must be an integer of at least 1"),
])
def test_bad_options_say_what_to_choose(uniform_xyz, kwargs, words):
    with pytest.raises(ValueError, match=words):
        generate_mesh(uniform_xyz, **kwargs)


def test_elements_are_numbered_with_materials(uniform_xyz):
    assert element_materials(4, 3).tolist() == [3, 3, 3, 3]
    with pytest.raises(ValueError, match="at least 1"):
        element_materials(2, 0)
    mesh = generate_mesh(uniform_xyz, material=3)
    assert mesh.element_ids.tolist() == list(range(1, mesh.triangles.shape[0] + 1))
    assert set(mesh.materials.tolist()) == {3}


def test_quality_of_an_equilateral_triangle():
    xy = np.array([[0, 0], [1, 0], [0.5, np.sqrt(3) / 2]])
    quality = triangle_quality(xy, np.array([[0, 1, 2]]))
    assert quality["min_angle"][0] == pytest.approx(60)
    assert quality["area"][0] == pytest.approx(np.sqrt(3) / 4)
    assert quality["aspect_ratio"][0] == pytest.approx(2 / np.sqrt(3))


def test_progress_reaches_the_end_and_cancel_stops_the_run(uniform_xyz):
    seen = []
    generate_mesh(uniform_xyz, progress=Progress(lambda f, m: seen.append(f)))
    fractions = [f for f in seen if f is not None]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    with pytest.raises(Cancelled):
        generate_mesh(uniform_xyz, progress=Progress(None, lambda: True))


def test_cancel_inside_the_boundary_loop_is_prompt():
    import time

    xyz = random_xyz(200000, seed=5)
    started = time.perf_counter()
    calls = {"n": 0}

    def cancel_after_a_few():
        calls["n"] += 1
        return calls["n"] > 3

    with pytest.raises(Cancelled):
        generate_mesh(xyz, progress=Progress(None, cancel_after_a_few))
    assert time.perf_counter() - started < 5.0


def test_mesh_within_a_given_boundary_drops_outside_nodes(uniform_xyz):
    square = shapely.box(200, 200, 800, 800)
    mesh = mesh_within_boundary(uniform_xyz, square)
    assert_valid_mesh(mesh, uniform_xyz)
    inside = shapely.intersects_xy(square, uniform_xyz[:, 0], uniform_xyz[:, 1])
    assert (~inside).any()
    reasons = dict(zip(mesh.dropped_rows.tolist(), mesh.dropped_reasons))
    assert all(reasons[i] == sc.OUTSIDE_BOUNDARY for i in np.flatnonzero(~inside))
    assert mesh.rings and len(mesh.rings[0]) > 10


def test_mesh_within_the_detected_boundary_equals_generate_mesh(sample_xyz):
    whole = generate_mesh(sample_xyz)
    again = mesh_within_boundary(sample_xyz, whole.boundary)
    np.testing.assert_array_equal(whole.triangles, again.triangles)
    paper = generate_mesh(sample_xyz, filter="boundary-nodes")
    again = mesh_within_boundary(sample_xyz, paper.boundary, filter="boundary-nodes")
    np.testing.assert_array_equal(paper.triangles, again.triangles)


@pytest.mark.parametrize("polygon, words", [
    (shapely.Polygon(), "empty"),
    (shapely.Polygon([(0, 0), (10, 10), (10, 0), (0, 10)]), "not valid"),
    (shapely.box(5000, 5000, 6000, 6000), "inside the boundary polygon"),
])
def test_mesh_within_a_bad_boundary_says_why(uniform_xyz, polygon, words):
    with pytest.raises(ValueError, match=words):
        mesh_within_boundary(uniform_xyz, polygon)
