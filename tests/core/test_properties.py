"""Property tests: the invariants hold on random, clustered, gridded, collinear-heavy,
duplicate-heavy and UTM-offset sets, for every boundary method and filter."""

import numpy as np
import pytest
import shapely
from hypothesis import assume, given
from hypothesis import strategies as st

from automesh.core import BOUNDARY_METHODS, FILTERS, generate_mesh
from automesh.core.adh import MIN_ELEMENT_AREA
from automesh.core.engine import pythoncdt_version
from automesh.core.topology import signed_areas


def uniform(rng, n):
    return rng.random((n, 2)) * 1000


def clustered(rng, n):
    centres = rng.random((4, 2)) * 1000
    which = rng.integers(0, 4, n)
    return centres[which] + rng.normal(0, 40, (n, 2))


def gridded(rng, n):
    side = max(3, int(np.sqrt(n)))
    gx, gy = np.meshgrid(np.arange(side) * 10.0, np.arange(side) * 7.0)
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    keep = rng.random(xy.shape[0]) > 0.15
    return xy[keep] if keep.sum() >= 3 else xy


def collinear_heavy(rng, n):
    t = rng.random(n) * 1000
    line = rng.integers(0, 3, n)
    xy = np.column_stack([t, line * 50.0 + 0.0 * t])
    extra = rng.random((max(3, n // 10), 2)) * [1000, 100]
    return np.vstack([xy, extra])


def duplicate_heavy(rng, n):
    base = rng.random((max(4, n // 4), 2)) * 1000
    return base[rng.integers(0, base.shape[0], n)]


def utm_offset(rng, n):
    return rng.random((n, 2)) * 2000 + [583000.0, 4507000.0]


ENGINES = ["qhull", pytest.param("pythoncdt", marks=pytest.mark.skipif(
    pythoncdt_version() is None, reason="PythonCDT is not installed"))]
KINDS = [uniform, clustered, gridded, collinear_heavy, duplicate_heavy, utm_offset]


@st.composite
def scatter_sets(draw):
    kind = draw(st.sampled_from(KINDS))
    n = draw(st.integers(min_value=8, max_value=400))
    seed = draw(st.integers(min_value=0, max_value=2**32 - 1))
    rng = np.random.default_rng(seed)
    xy = kind(rng, n)
    return np.column_stack([xy, rng.random(xy.shape[0]) * 20 - 5])


def mesh_or_none(xyz, **options):
    try:
        return generate_mesh(xyz, **options)
    except ValueError as error:
        # Only sets that really have no area, or none left by the paper's filter, may be refused.
        assert any(words in str(error) for words in ("one straight line", "at least three", "no element is left"))
        return None


def check_invariants(xyz, mesh, rule):
    xy = mesh.nodes[:, :2]
    local = xy - xy.mean(axis=0)
    areas = signed_areas(local, mesh.triangles)
    assert (areas > 0).all(), "counter-clockwise"
    assert (areas >= MIN_ELEMENT_AREA).all() or np.ptp(xy, axis=0).max() < 1, "above AdH's area"
    polygons = shapely.polygons(xy[mesh.triangles])
    union = shapely.union_all(polygons)
    assert union.area == pytest.approx(areas.sum(), rel=1e-7), "no two triangles overlap"
    assert mesh.boundary.is_valid, shapely.is_valid_reason(mesh.boundary)
    assert np.array_equal(np.unique(mesh.triangles), np.arange(mesh.nodes.shape[0])), "every node in an element"
    assert np.array_equal(mesh.nodes, xyz[mesh.node_rows])
    assert mesh.nodes.shape[0] + mesh.dropped_rows.size == xyz.shape[0], "every node meshed or dropped"
    assert not np.isin(mesh.dropped_rows, mesh.node_rows).any()
    assert all(mesh.dropped_reasons)
    # every kept element lies inside the boundary (its centroid for the centroid rule; for the
    # paper's rule, it is never made of three boundary nodes)
    if rule == "centroid":
        c = xy[mesh.triangles].mean(axis=1)
        assert shapely.contains_xy(mesh.boundary, c[:, 0], c[:, 1]).all()
    else:
        vertices = {tuple(v) for v in shapely.get_coordinates(mesh.boundary).tolist()}
        on_boundary = np.array([tuple(p) in vertices for p in xy.tolist()])
        assert not on_boundary[mesh.triangles].all(axis=1).any()
    # the boundary encloses every meshed node
    assert shapely.covers(mesh.boundary.buffer(1e-9 * max(1.0, np.ptp(xy, axis=0).max())),
                          shapely.points(xy)).all()


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("method", BOUNDARY_METHODS)
@pytest.mark.parametrize("rule", FILTERS)
@given(xyz=scatter_sets())
def test_invariants(method, rule, engine, xyz):
    before = xyz.copy()
    mesh = mesh_or_none(xyz, boundary_method=method, filter=rule, engine=engine)
    assume(mesh is not None)
    check_invariants(xyz, mesh, rule)
    np.testing.assert_array_equal(xyz, before, "the input is left as it is")


def triangle_set(mesh):
    xy = mesh.nodes[:, :2]
    return {tuple(sorted(map(tuple, xy[t].tolist()))) for t in mesh.triangles}


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("method", BOUNDARY_METHODS)
@given(xyz=scatter_sets(), seed=st.integers(0, 1000))
def test_same_input_same_mesh_also_shuffled(method, engine, xyz, seed):
    # Duplicate positions with different depths are kept first-come; give them one depth so
    # that the shuffled set is the same scatter set.
    _, first = np.unique(xyz[:, :2], axis=0, return_index=True)
    xyz = xyz[np.sort(first)]
    mesh = mesh_or_none(xyz, boundary_method=method, engine=engine)
    assume(mesh is not None)
    again = generate_mesh(xyz.copy(), boundary_method=method, engine=engine)
    np.testing.assert_array_equal(mesh.triangles, again.triangles)
    order = np.random.default_rng(seed).permutation(xyz.shape[0])
    shuffled = generate_mesh(xyz[order], boundary_method=method, engine=engine)
    assert triangle_set(shuffled) == triangle_set(mesh)
