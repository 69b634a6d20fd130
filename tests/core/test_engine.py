"""The triangulation engines: PythonCDT and scipy's Qhull give the same triangles, up to the
choice among cocircular points, and the fallback works without PythonCDT."""

import numpy as np
import pytest

from automesh.core import engine as engines
from automesh.core import generate_mesh, triangulate
from automesh.core.topology import signed_areas

from ..conftest import needs_cdt, random_xyz


def triangle_set(triangles):
    return {tuple(sorted(t)) for t in triangles.tolist()}


def assert_delaunay(xy, triangles):
    """Every triangle's circumcircle holds no other point (checked against its neighbourhood)."""
    from scipy.spatial import cKDTree

    p = xy[triangles]
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    sa, sb, sc = (a ** 2).sum(1), (b ** 2).sum(1), (c ** 2).sum(1)
    d = 2 * (a[:, 0] * (b[:, 1] - c[:, 1]) + b[:, 0] * (c[:, 1] - a[:, 1]) + c[:, 0] * (a[:, 1] - b[:, 1]))
    ux = (sa * (b[:, 1] - c[:, 1]) + sb * (c[:, 1] - a[:, 1]) + sc * (a[:, 1] - b[:, 1])) / d
    uy = (sa * (c[:, 0] - b[:, 0]) + sb * (a[:, 0] - c[:, 0]) + sc * (b[:, 0] - a[:, 0])) / d
    radius = np.hypot(a[:, 0] - ux, a[:, 1] - uy)
    inside = cKDTree(xy).query_ball_point(np.column_stack([ux, uy]), radius * (1 - 1e-9))
    assert all(set(found) <= set(t) for found, t in zip(inside, triangles.tolist()))


@needs_cdt
@pytest.mark.parametrize("seed", range(5))
def test_both_engines_give_the_same_triangles_on_points_in_general_position(seed):
    xy = random_xyz(3000, seed=seed, offset=(583000.0, 4507000.0))[:, :2]
    cdt, qhull = triangulate(xy, "pythoncdt"), triangulate(xy, "qhull")
    assert (cdt.engine, qhull.engine) == ("pythoncdt", "qhull")
    assert triangle_set(cdt.triangles) == triangle_set(qhull.triangles)
    for result in (cdt, qhull):
        assert (signed_areas(xy, result.triangles) > 0).all()
        t, k = np.nonzero(result.neighbours >= 0)
        shared = [set(result.triangles[a]) & set(result.triangles[result.neighbours[a, j]]) for a, j in zip(t, k)]
        opposite = [set(result.triangles[a]) - {result.triangles[a, j]} for a, j in zip(t, k)]
        assert shared == opposite, "the neighbour across the edge opposite each corner"


@needs_cdt
def test_on_a_grid_the_engines_may_split_squares_differently_but_both_are_delaunay():
    gx, gy = np.meshgrid(np.arange(40.0), np.arange(30.0))
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    cdt, qhull = triangulate(xy, "pythoncdt"), triangulate(xy, "qhull")
    assert cdt.triangles.shape == qhull.triangles.shape == (2 * 39 * 29, 3)
    for result in (cdt, qhull):
        assert_delaunay(xy, result.triangles)
    reverse = np.arange(len(xy))[::-1]
    again = triangulate(xy[reverse], "pythoncdt")
    assert triangle_set(reverse[again.triangles]) == triangle_set(cdt.triangles), \
        "the same point set in another order gives the same triangles"


@needs_cdt
@pytest.mark.parametrize("layout", ["random", "grid"])
def test_the_super_triangle_is_dropped_as_cdt_itself_erases_it(layout):
    import pythoncdt as cdt

    if layout == "random":
        xy = random_xyz(5000, seed=3)[:, :2] - 500.0
    else:  # cocircular squares and a hull of long straight runs
        gx, gy = np.meshgrid(np.arange(60.0), np.arange(45.0))
        xy = np.column_stack([gx.ravel(), gy.ravel()]) - 30.0
    triangles, neighbours = engines.delaunay(xy, "pythoncdt")
    erased = cdt.Triangulation(cdt.VertexInsertionOrder.AUTO, cdt.IntersectingConstraintEdges.NOT_ALLOWED, 0.0)
    erased.insert_vertices(np.ascontiguousarray(xy))
    erased.erase_super_triangle()
    table = erased.triangles_array(copy=True)
    assert np.array_equal(triangles, table["vertices"].astype(np.int64)), "the same triangles in the same order"
    assert np.array_equal(neighbours, table["neighbors"].view(np.int32)[:, [1, 2, 0]].astype(np.int64))
    assert (neighbours < 0).any() and neighbours.max() < triangles.shape[0]


@pytest.mark.parametrize("engine", ["qhull", pytest.param("pythoncdt", marks=needs_cdt)])
def test_points_coinciding_to_within_rounding_are_left_out_by_both(engine):
    xy = random_xyz(500, seed=3)[:, :2]
    xy = np.vstack([xy, xy[:4] + 1e-11])
    result = triangulate(xy, engine)
    assert sorted(result.left_out.tolist()) == [500, 501, 502, 503]
    assert np.unique(result.triangles).size == 500


def test_auto_falls_back_to_qhull_and_says_how_to_get_pythoncdt(monkeypatch):
    monkeypatch.setattr(engines, "pythoncdt_version", lambda: None)
    assert engines.resolve("auto") == "qhull"
    result = triangulate(random_xyz(200, seed=1)[:, :2])
    assert result.engine == "qhull"
    assert "pip install pythoncdt" in result.describe()
    with pytest.raises(ValueError, match="pip install pythoncdt"):
        engines.resolve("pythoncdt")
    with pytest.raises(ValueError, match="unknown triangulation engine"):
        engines.resolve("triangle")


@needs_cdt
def test_the_pipeline_gives_the_same_mesh_on_both_engines(sample_xyz):
    cdt = generate_mesh(sample_xyz, engine="pythoncdt")
    qhull = generate_mesh(sample_xyz, engine="qhull")
    np.testing.assert_array_equal(cdt.node_rows, qhull.node_rows)
    assert triangle_set(cdt.triangles) == triangle_set(qhull.triangles)
    assert [r.tolist() for r in cdt.rings] == [r.tolist() for r in qhull.rings]
