"""Vessel routing on the demo harbour: a route through the inlet where it is deep enough, none
where it is not, with the controlling depth checked against an independent search."""

import numpy as np
import pytest

from automesh.core import Mesh, generate_mesh
from automesh.core.route import NoRouteError, vessel_route, water_depth

OFFSET = np.array([500000.0, 4000000.0])
SEA, BASIN = OFFSET + [0.0, -1500.0], OFFSET + [-1000.0, 1000.0]


@pytest.fixture(scope="module")
def harbour(sample_xyz):
    return generate_mesh(sample_xyz + [*OFFSET, 0.0], crs="EPSG:32618")


def deepest_passage(mesh: Mesh, depth: np.ndarray, a: int, b: int) -> float:
    """The oracle: the largest threshold at which a and b are connected through nodes at least that
    deep (bisection on the node depths, connected components at each)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    t = mesh.triangles
    rows, cols = t[:, [0, 1, 2]].ravel(), t[:, [1, 2, 0]].ravel()
    levels = np.unique(depth[np.isfinite(depth)])
    low, high = 0, levels.size - 1
    while low < high:
        middle = (low + high + 1) // 2
        wet = depth >= levels[middle]
        keep = wet[rows] & wet[cols]
        graph = coo_matrix((np.ones(keep.sum()), (rows[keep], cols[keep])), shape=(depth.size,) * 2)
        _, label = connected_components(graph, directed=False)
        if wet[a] and wet[b] and label[a] == label[b]:
            low = middle
        else:
            high = middle - 1
    return float(levels[low])


def nearest(mesh, point):
    return int(np.argmin(np.hypot(*(mesh.nodes[:, :2] - point).T)))


def depth_along(mesh: Mesh, depth: np.ndarray, path: np.ndarray, step: float = 2.0) -> np.ndarray:
    """Depth sampled every ``step`` m along ``path``, linear in the element holding each sample
    (NaN outside the mesh): an independent check that the route stays in deep water."""
    samples = []
    for p, q in zip(path[:-1], path[1:]):
        count = max(2, int(np.hypot(*(q - p)) / step))
        samples.append(p + np.linspace(0, 1, count)[:, None] * (q - p))
    points = np.vstack(samples)
    xy, tri = mesh.nodes[:, :2], mesh.triangles
    a, b, c = xy[tri[:, 0]], xy[tri[:, 1]], xy[tri[:, 2]]
    out = np.full(points.shape[0], np.nan)
    for k, point in enumerate(points):
        w0 = (b[:, 0] - point[0]) * (c[:, 1] - point[1]) - (b[:, 1] - point[1]) * (c[:, 0] - point[0])
        w1 = (c[:, 0] - point[0]) * (a[:, 1] - point[1]) - (c[:, 1] - point[1]) * (a[:, 0] - point[0])
        w2 = (a[:, 0] - point[0]) * (b[:, 1] - point[1]) - (a[:, 1] - point[1]) * (b[:, 0] - point[0])
        inside = np.flatnonzero((w0 >= -1e-9) & (w1 >= -1e-9) & (w2 >= -1e-9))
        if inside.size:
            e = inside[0]
            w = np.array([w0[e], w1[e], w2[e]]) / (w0[e] + w1[e] + w2[e])
            out[k] = w @ depth[tri[e]]
    return out


def test_a_shallow_draft_goes_from_the_sea_through_the_inlet_into_the_basin(harbour):
    route = vessel_route(harbour, SEA, BASIN, draft=1.0, under_keel=0.5)
    local = route.path - OFFSET
    assert np.allclose(route.path[0], SEA) and np.allclose(route.path[-1], BASIN), "from the point to the point"
    through_inlet = local[(local[:, 1] > 60) & (local[:, 1] < 330)]
    assert through_inlet.size == 0 or (np.abs(through_inlet[:, 0]) < 50).all(), "inside the 100 m inlet"
    depth = water_depth(harbour)
    sampled = depth_along(harbour, depth, route.path)
    assert not np.isnan(sampled).any(), "the route stays inside the mesh"
    assert sampled.min() >= 1.5 - 1e-9, "only over water at least draft plus clearance deep"
    assert route.min_depth == pytest.approx(sampled.min(), abs=0.05) and route.min_depth >= 1.5
    straight = float(np.hypot(*(BASIN - SEA)))
    along_edges = float(np.hypot(*np.diff(harbour.nodes[route.node_path, :2], axis=0).T).sum())
    assert straight <= route.length <= along_edges + np.hypot(*(SEA - harbour.nodes[route.node_path[0], :2])) \
        + np.hypot(*(BASIN - harbour.nodes[route.node_path[-1], :2]))
    assert len(route.path) < len(route.node_path) / 3, "pulled straight, not zig-zagging along edges"


def test_a_draft_deeper_than_the_passage_gets_no_route_and_the_controlling_depth(harbour):
    depth = water_depth(harbour)
    oracle = deepest_passage(harbour, depth, nearest(harbour, SEA), nearest(harbour, BASIN))
    route = vessel_route(harbour, SEA, BASIN, draft=1.0)
    assert route.controlling_depth == pytest.approx(oracle, abs=0.01)
    with pytest.raises(NoRouteError) as error:
        vessel_route(harbour, SEA, BASIN, draft=oracle, under_keel=0.5, snap_tolerance=50.0)
    message = str(error.value)
    assert f"the deepest passage is {oracle:.2f} m" in message and "reduce DRAFT" in message
    x, y = (float(v) for v in message.split(" at (")[1].split(")")[0].split(", "))
    assert np.hypot(x - OFFSET[0], y - OFFSET[1] - 300) < 600, "the bottleneck is named near the inlet"
    raised = vessel_route(harbour, SEA, BASIN, draft=oracle, under_keel=0.5, water_level=1.0, snap_tolerance=50.0)
    assert raised.controlling_depth == pytest.approx(oracle + 1.0, abs=0.01), "a higher water level opens it"


def test_start_on_land_is_an_error_or_snapped_within_the_tolerance(harbour):
    land = OFFSET + [-1000.0, 150.0]  # on the barrier beside the inlet
    with pytest.raises(ValueError, match="the start point .* set SNAP_TOLERANCE to at least .* to start at that node") \
            as error:
        vessel_route(harbour, land, BASIN, draft=0.5)
    needed = int(str(error.value).split("at least ")[1].split(" m")[0])
    with pytest.raises(ValueError, match="the end point .* set SNAP_TOLERANCE to at least .* to end at that node"):
        vessel_route(harbour, BASIN, land, draft=0.5)
    route = vessel_route(harbour, land, BASIN, draft=0.5, snap_tolerance=needed)
    assert 0 < route.snapped[0] <= needed and route.snapped[1] == 0.0
    with pytest.raises(ValueError, match="outside the mesh"):
        vessel_route(harbour, OFFSET + [9000.0, 9000.0], BASIN, draft=0.5)


def test_a_depth_dataset_replaces_water_level_minus_bed(harbour):
    depth = np.full(harbour.nodes.shape[0], 10.0)
    route = vessel_route(harbour, SEA, BASIN, draft=6.0, depth=depth)
    assert route.controlling_depth == pytest.approx(10.0)
    with pytest.raises(ValueError, match="values for"):
        vessel_route(harbour, SEA, BASIN, draft=1.0, depth=depth[:10])


def test_bad_numbers_are_refused(harbour):
    for kwargs in ({"draft": -1.0}, {"draft": float("nan")}, {"draft": 1.0, "snap_tolerance": -5.0}):
        with pytest.raises(ValueError):
            vessel_route(harbour, SEA, BASIN, **kwargs)
