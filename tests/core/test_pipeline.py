"""Steps 4 to 6 and generate_mesh as a whole."""

import numpy as np
import pytest
import shapely

from automesh.core import generate_mesh, mesh_within_boundary, triangulate
from automesh.core import scatter as sc
from automesh.core.filtering import filter_elements
from automesh.core.mesh import format_elements, triangle_quality
from automesh.core.progress import Cancelled, Progress
from automesh.core.triangulate import signed_areas

from ..conftest import random_xyz


def assert_valid_mesh(mesh):
    xy = mesh.nodes[:, :2]
    areas = signed_areas(xy - xy.mean(axis=0), mesh.triangles)
    assert (areas > 0).all(), "counter-clockwise, no zero area"
    assert np.array_equal(mesh.element_ids, np.arange(1, mesh.triangles.shape[0] + 1))
    assert (mesh.materials >= 1).all()
    in_mesh = np.zeros(mesh.nodes.shape[0], bool)
    in_mesh[mesh.triangles.ravel()] = True
    assert not (in_mesh[mesh.dropped]).any(), "a dropped node is not in an element"
    assert in_mesh.sum() + mesh.dropped.size == mesh.nodes.shape[0], "every node accounted for"
    assert len(mesh.dropped_reasons) == mesh.dropped.size
    assert set(mesh.dropped_reasons) <= set(sc.DROP_REASONS)
    # no two triangles overlap: their areas add up to the area of their union
    union = shapely.union_all(shapely.polygons(xy[mesh.triangles]))
    assert union.area == pytest.approx(areas.sum(), rel=1e-9)


def test_uniform_set_meshes_every_node_with_the_centroid_filter(uniform_xyz):
    mesh = generate_mesh(uniform_xyz)
    assert_valid_mesh(mesh)
    assert mesh.dropped.size == 0
    assert mesh.boundary.is_valid
    assert np.array_equal(mesh.nodes, uniform_xyz)


def test_paper_filter_never_keeps_an_element_of_three_boundary_nodes(uniform_xyz):
    mesh = generate_mesh(uniform_xyz, filter="boundary-nodes")
    assert_valid_mesh(mesh)
    on_boundary = np.zeros(len(uniform_xyz), bool)
    on_boundary[mesh.boundary_nodes] = True
    assert not on_boundary[mesh.triangles].all(axis=1).any()


def test_paper_filter_drops_nodes_on_sparse_sets_and_says_why():
    # The paper: "lower-density scatter sets displayed a tendency to drop a small number of nodes".
    dropped = [generate_mesh(random_xyz(64, seed=s), filter="boundary-nodes") for s in range(10)]
    assert sum(m.dropped.size for m in dropped) > 0
    for mesh in dropped:
        assert_valid_mesh(mesh)
        assert set(mesh.dropped_reasons) <= {sc.NO_ELEMENT}


def test_centroid_filter_removes_webbing_across_a_bay(sample_xyz):
    mesh = generate_mesh(sample_xyz)
    assert_valid_mesh(mesh)
    centroids = sample_xyz[mesh.triangles, :2].mean(axis=1)
    assert shapely.contains_xy(mesh.boundary, centroids[:, 0], centroids[:, 1]).all()
    # the land between sea and basin (y 60..300, away from the inlet) is not meshed
    land = shapely.box(-1500, 80, -200, 280)
    triangles = shapely.polygons(sample_xyz[mesh.triangles, :2])
    assert shapely.area(shapely.intersection(triangles, land)).sum() < 0.02 * land.area


def test_dropped_nodes_keep_input_positions():
    xyz = random_xyz(300, seed=3)
    xyz = np.vstack([xyz, xyz[:5]])
    xyz[10, 2] = np.nan
    mesh = generate_mesh(xyz)
    assert_valid_mesh(mesh)
    reasons = dict(zip(mesh.dropped.tolist(), mesh.dropped_reasons))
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


def test_elements_are_numbered_with_materials():
    ids, materials = format_elements(np.zeros((4, 3), np.int64), 3)
    assert ids.tolist() == [1, 2, 3, 4] and materials.tolist() == [3, 3, 3, 3]
    with pytest.raises(ValueError, match="at least 1"):
        format_elements(np.zeros((2, 3), np.int64), 0)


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
    assert_valid_mesh(mesh)
    inside = shapely.intersects_xy(square, uniform_xyz[:, 0], uniform_xyz[:, 1])
    reasons = dict(zip(mesh.dropped.tolist(), mesh.dropped_reasons))
    assert all(reasons[i] == sc.OUTSIDE_BOUNDARY for i in np.flatnonzero(~inside))
    assert mesh.boundary_rings and len(mesh.boundary_rings[0]) > 10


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
