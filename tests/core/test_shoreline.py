"""What the user already has: WATER and LAND polygons, and BREAKLINES, with both kinds of mesh."""

import numpy as np
import pytest
import realdata
import shapely

from automesh.core import generate_mesh, mesh_within_boundary
from automesh.core import scatter as sc
from automesh.core.mesh import NO_ROW
from automesh.core.remesh import QualityOptions, quality_mesh
from automesh.core.remesh.domain import OPENING_RADIUS
from automesh.core.shoreline import Shoreline, noded_lines
from automesh.core.topology import signed_areas

from ..conftest import needs_cdt, needs_gmsh


def grid_xyz(step=20.0, size=1000.0, seed=5):
    """Jittered soundings over a square, z a linear bed (so interpolation is exact)."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(0, size + 1, step), np.arange(0, size + 1, step))
    xy = np.column_stack([x.ravel(), y.ravel()]) + rng.normal(0, 0.1 * step, (x.size, 2))
    return np.column_stack([xy + 600000.0, 3.0 + 0.01 * xy[:, 0] + 0.002 * xy[:, 1]])


def union_of(xy, triangles):
    polygons = shapely.polygons(xy[triangles][:, :, :2])
    try:
        return shapely.coverage_union_all(polygons)
    except shapely.errors.GEOSException:  # a human mesh with overlapping elements
        return shapely.union_all(polygons)


def domain(mesh):
    return union_of(mesh.nodes, mesh.triangles)


def mesh_edges(mesh):
    t = mesh.triangles
    return np.unique(np.sort(np.vstack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0)


def assert_followed(mesh, lines, tolerance):
    """Every part of ``lines`` inside the mesh is a chain of element edges, and no element has
    a line through its interior."""
    edges = mesh_edges(mesh)
    segments = shapely.linestrings(mesh.nodes[edges][:, :, :2])
    triangles = shapely.polygons(mesh.nodes[mesh.triangles][:, :, :2])
    water = domain(mesh)
    for line in lines:
        inside = shapely.intersection(shapely.LineString(np.asarray(line)[:, :2]), water)
        assert inside.length > 0
        ends = mesh.nodes[edges][:, :, :2]
        on_line = (shapely.distance(inside, shapely.points(ends[:, 0])) < tolerance) & \
            (shapely.distance(inside, shapely.points(ends[:, 1])) < tolerance)
        covered = shapely.union_all(segments[on_line])
        assert shapely.difference(inside, shapely.buffer(covered, tolerance)).length < tolerance
        crossed = shapely.intersects(shapely.buffer(triangles, -tolerance), inside)
        assert not crossed.any(), f"{int(crossed.sum())} elements have the line through them"


def test_land_polygons_drop_the_soundings_on_land_and_the_elements_over_it():
    xyz = grid_xyz()
    land = shapely.box(600300, 600300, 600600, 600550)
    mesh = generate_mesh(xyz, shoreline=Shoreline(land=land))
    on_land = shapely.contains_xy(land, xyz[:, 0], xyz[:, 1])
    assert set(mesh.dropped_rows[np.array(mesh.dropped_reasons) == sc.ON_LAND]) == set(np.flatnonzero(on_land))
    assert mesh.nodes.shape[0] + mesh.dropped_rows.size == xyz.shape[0]
    centroids = mesh.nodes[mesh.triangles][:, :, :2].mean(axis=1)
    assert not shapely.contains_xy(land, centroids[:, 0], centroids[:, 1]).any()
    assert len(mesh.rings) == 2  # the land is an island of the mesh
    # The mesh's boundary polygon is the water domain: the detected one without the land.
    assert shapely.area(shapely.intersection(mesh.boundary, land)) < 1e-9 * land.area
    # the mesh of soundings stops within a sounding spacing (20 m) of the shore
    assert shapely.area(shapely.symmetric_difference(mesh.boundary, domain(mesh))) < land.length * 20.0


def test_water_polygons_keep_the_mesh_inside_them_and_a_shore_sounding_is_water():
    xyz = grid_xyz()
    water = shapely.Polygon([(600000, 600000), (601000, 600000), (601000, 600400), (600500, 600900)])
    on_shore = np.array([[600750.0, 600650.0, 5.0]])  # on the slanted side of the polygon
    mesh = generate_mesh(np.vstack([xyz, on_shore]), shoreline=Shoreline(water=water))
    assert xyz.shape[0] not in set(mesh.dropped_rows.tolist())
    assert shapely.area(shapely.difference(domain(mesh), water)) < 1e-3 * water.area


def test_invalid_or_empty_shoreline_polygons_are_refused_with_the_fix():
    bow_tie = shapely.Polygon([(0, 0), (10, 10), (10, 0), (0, 10)])
    with pytest.raises(ValueError, match="Fix geometries"):
        Shoreline(land=bow_tie)
    with pytest.raises(ValueError, match="no polygon"):
        Shoreline(water=shapely.Polygon())
    with pytest.raises(ValueError, match="must hold polygons"):
        Shoreline(land=shapely.LineString([(0, 0), (1, 1)]))
    with pytest.raises(ValueError, match="every node is on land"):
        generate_mesh(grid_xyz(), shoreline=Shoreline(land=shapely.box(0, 0, 2e6, 2e6)))


def test_mesh_within_boundary_takes_the_shoreline_too():
    xyz = grid_xyz()
    land = shapely.box(600000, 600000, 600400, 601100)
    mesh = mesh_within_boundary(xyz, shapely.box(599990, 599990, 601010, 601010), shoreline=Shoreline(land=land))
    assert sc.ON_LAND in set(mesh.dropped_reasons)
    # Elements straddle the shore by at most part of an element (the centroid rule).
    assert shapely.area(shapely.intersection(domain(mesh), land)) < 1e-3 * shapely.area(domain(mesh))


@pytest.mark.parametrize("name", ["shinnecock", "mississippi", "apes"])
def test_the_human_outline_as_water_or_land_recovers_the_human_mesh(name):
    case = realdata.projected_case(name)
    if case is None:
        pytest.skip(realdata.missing_reason(*realdata.CASES[name]))
    xyz, triangles = case
    truth = union_of(xyz, triangles)
    land = shapely.difference(shapely.box(*shapely.bounds(truth)).buffer(1000.0), truth)
    for shoreline in (Shoreline(water=truth), Shoreline(land=land)):
        mesh = generate_mesh(xyz, shoreline=shoreline)
        meshed = domain(mesh)
        iou = shapely.area(shapely.intersection(meshed, truth)) / shapely.area(shapely.union(meshed, truth))
        web = shapely.area(shapely.difference(meshed, truth)) / truth.area
        assert iou >= 0.999 and web <= 0.001, (name, iou, web)


def test_crossing_breaklines_are_noded_and_keep_their_z_along_them():
    lines = [np.array([[0.0, 0.0, 1.0], [10.0, 10.0, 2.0]]), np.array([[0.0, 10.0, np.nan], [10.0, 0.0, np.nan]])]
    pieces = noded_lines(lines)
    assert len(pieces) == 4
    crossing = [p for p in pieces if np.allclose(p[-1, :2], [5.0, 5.0]) or np.allclose(p[0, :2], [5.0, 5.0])]
    assert len(crossing) == 4
    at_crossing = {float(v[2]) for p in pieces for v in p if np.allclose(v[:2], [5.0, 5.0])}
    assert at_crossing == {1.5}  # interpolated along the line that has z


@needs_cdt
def test_breaklines_in_a_soundings_mesh_are_chains_of_element_edges():
    xyz = grid_xyz()
    lines = [np.array([[600100.0, 600120.0, 1.0], [600880.0, 600830.0, 1.0], [600930.0, 600150.0, 1.0]]),
             np.array([[600090.0, 600800.0], [600800.0, 600090.0]])]
    mesh = generate_mesh(xyz, breaklines=lines)
    assert_followed(mesh, lines, 1e-6)
    assert (signed_areas(mesh.nodes[:, :2] - mesh.nodes[:, :2].mean(axis=0), mesh.triangles) > 0).all()
    made = mesh.node_rows == NO_ROW
    assert made.any() and mesh.nodes.shape[0] - made.sum() + mesh.dropped_rows.size == xyz.shape[0]
    on_first = shapely.distance(shapely.LineString(lines[0][:, :2]), shapely.points(mesh.nodes[made, :2])) < 1e-6
    assert np.allclose(mesh.nodes[made][on_first, 2], 1.0)  # the line's own z
    bed = 3.0 + 0.01 * (mesh.nodes[made][~on_first, 0] - 600000) + 0.002 * (mesh.nodes[made][~on_first, 1] - 600000)
    assert np.allclose(mesh.nodes[made][~on_first, 2], bed, atol=1e-6)  # from the soundings' TIN


def test_breaklines_without_pythoncdt_say_how_to_install_it():
    with pytest.raises(ValueError, match="pip install pythoncdt"):
        generate_mesh(grid_xyz(), engine="qhull", breaklines=[np.array([[600100.0, 600100.0], [600900.0, 600900.0]])])


@needs_cdt
def test_breaklines_follow_real_coordinates_and_add_no_web_over_land():
    name = "shinnecock"
    case = realdata.projected_case(name)
    if case is None:
        pytest.skip(realdata.missing_reason(*realdata.CASES[name]))
    xyz, _ = case
    west, south = xyz[:, :2].min(axis=0)
    east, north = xyz[:, :2].max(axis=0)
    lines = [np.array([[west + 0.1 * (east - west), south + 0.1 * (north - south)],
                       [east - 0.1 * (east - west), north - 0.1 * (north - south)]]),
             np.array([[west, 0.5 * (south + north)], [east, 0.5 * (south + north)]])]
    plain = generate_mesh(xyz)
    mesh = generate_mesh(xyz, breaklines=lines)
    assert_followed(mesh, lines, 1e-6 * (east - west))
    # The lines run over land too: they must not mesh it.
    assert shapely.area(shapely.difference(domain(mesh), plain.boundary)) < 1e-6 * plain.boundary.area


@needs_gmsh
def test_a_quality_mesh_embeds_breaklines_up_to_the_shore_and_takes_the_shoreline_exactly():
    xyz = grid_xyz(step=25.0)
    water = shapely.Polygon([(600100, 600100), (600900, 600100), (600900, 600450), (600550, 600850),
                             (600100, 600850)])  # inside the soundings: the shoreline is all the boundary
    soundings = generate_mesh(xyz, shoreline=Shoreline(water=water))
    line = np.array([[599950.0, 600500.0, 7.5], [600700.0, 600520.0, 7.5], [601050.0, 600100.0, 7.5]])
    mesh = quality_mesh(soundings, options=QualityOptions(element_size=40.0), breaklines=[line])
    assert_followed(mesh, [line], 1e-6)
    ring_nodes = mesh.nodes[np.concatenate(mesh.rings), :2]
    off = shapely.distance(water.boundary, shapely.points(ring_nodes))
    # The shoreline, exactly; the corners (90 degrees at the sharpest) only rounded by the opening
    # (a disk of OPENING_RADIUS times MIN_SIZE, 8 m), which leaves a right angle's tip by r(sqrt 2 - 1).
    assert np.median(off) < 1e-6 and off.max() <= OPENING_RADIUS * 8.0 * (np.sqrt(2.0) - 1.0) + 1e-6
    assert shapely.area(shapely.difference(domain(mesh), water)) < 1e-6 * water.area
    on_line = shapely.distance(shapely.LineString(line[:, :2]), shapely.points(mesh.nodes[:, :2])) < 1e-6
    assert on_line.sum() > 20 and np.allclose(mesh.nodes[on_line, 2], 7.5)
    assert mesh.quality["min_angle"].min() > 15.0


def test_the_steps_with_a_shoreline_give_the_whole_pipeline_s_mesh():
    from automesh.core import find_boundary

    xyz = grid_xyz()
    shoreline = Shoreline(land=shapely.box(600300, 600300, 600600, 600550))
    whole = generate_mesh(xyz, shoreline=shoreline)
    steps = mesh_within_boundary(xyz, find_boundary(xyz, shoreline=shoreline).polygon, shoreline=shoreline)
    assert steps.triangles.shape[0] == whole.triangles.shape[0]
    assert sorted(steps.dropped_rows.tolist()) == sorted(whole.dropped_rows.tolist())



def levee_water(width=8.0, spacing=40.0):
    """Water on both sides of a levee ``width`` m wide from the left shore to x = 800, the
    banks' ring vertices ``spacing`` apart and staggered by half of it (as resampled rings are)."""
    low, high = 300.0 - 0.5 * width, 300.0 + 0.5 * width
    upper = [(x, high) for x in np.arange(0.5 * spacing, 800.0, spacing)]
    lower = [(x, low) for x in np.arange(800.0 - spacing, 0.0, -spacing)]
    return shapely.Polygon([(0.0, 0.0), (1000.0, 0.0), (1000.0, 600.0), (0.0, 600.0), (0.0, high)] + upper
                           + [(800.0, high), (800.0, low)] + lower + [(0.0, low)])


def clearance(polygon):
    """The smallest distance from a ring vertex to a segment of the ring not ending on it."""
    ring = np.asarray(polygon.exterior.coords)[:-1]
    segments = shapely.linestrings(np.stack([ring, np.roll(ring, -1, axis=0)], axis=1))
    distance = shapely.distance(shapely.points(ring)[:, None], segments[None, :])
    count = ring.shape[0]
    distance[np.arange(count), np.arange(count)] = np.inf
    distance[np.arange(count), np.arange(count) - 1] = np.inf
    return float(distance.min())


def test_a_breakline_across_a_levee_ends_on_a_vertex_of_each_bank_it_crosses():
    from automesh.core.remesh.domain import embedded_lines
    from automesh.core.remesh.sizing import SizeField

    water = levee_water()
    size = SizeField(points=np.array([[-100.0, -100.0], [1100.0, -100.0], [1100.0, 700.0], [-100.0, 700.0]]),
                     triangles=np.array([[0, 1, 2], [0, 2, 3]]), values=np.full(4, 40.0))
    # Oblique to the levee: it crosses the lower bank at x = 178, nearer to a vertex of the
    # upper bank (180, 304) than to any of its own, and the upper bank at x = 200, nearer to
    # the lower bank's (200, 296).
    line = np.array([[68.0, 256.0, np.nan], [310.0, 344.0, np.nan]])
    snapped, pieces, note = embedded_lines([line], water, size)
    assert "2 of 2 shore crossings on a boundary node" in note
    ring = np.asarray(snapped.exterior.coords)[:-1]
    for end in ((178.0, 296.0), (200.0, 304.0)):
        assert np.hypot(*(ring - end).T).min() < 1e-9
    # Each bank's own vertex moved: the water is not pinched to a point across the levee.
    assert clearance(snapped) > 0.5 * 8.0
    assert len(pieces) == 2 and all(shapely.covered_by(shapely.LineString(p[:, :2]), snapped) for p in pieces)
