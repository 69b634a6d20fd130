"""The adaptive boundary: islands, separate water bodies, narrow water, survey lines, no bow-ties,
no dropped nodes."""

from dataclasses import replace

import numpy as np
import pytest
import shapely
import synthetic

from automesh.core import find_boundary, generate_mesh
from automesh.core.boundary import detect_boundary
from automesh.core.boundary.adaptive import DEFAULT_THRESHOLDS, carve
from automesh.core.topology import boundary_edges
from automesh.core.triangulate import triangulate

from ..conftest import random_xyz


def domain(mesh):
    return shapely.union_all(shapely.polygons(mesh.nodes[mesh.triangles, :2]))


def bow_ties(mesh):
    degree = np.bincount(boundary_edges(mesh.triangles).ravel(), minlength=mesh.nodes.shape[0])
    return int((degree > 2).sum())


def fit(mesh, truth):
    area = domain(mesh)
    return shapely.area(shapely.intersection(area, truth)) / shapely.area(shapely.union(area, truth))


@pytest.fixture(scope="module")
def harbour_mesh(sample_xyz):
    return generate_mesh(sample_xyz)


def test_the_sample_island_is_open_and_the_inlet_and_river_are_meshed(harbour_mesh):
    area = domain(harbour_mesh)
    assert not area.contains(shapely.Point(500, 1400)), "the island is a hole"
    assert area.contains(shapely.Point(0, 150)), "the 100 m inlet is water"
    assert area.contains(shapely.Point(-900 + 150 * np.sin(500 / 200), 2500)), "the river is water"
    land = shapely.box(-1500, 100, -300, 250)
    assert shapely.intersection(area, land).area < 0.01 * land.area, "no web across the barrier"
    assert harbour_mesh.dropped_rows.size == 0
    assert bow_ties(harbour_mesh) == 0
    assert len(harbour_mesh.rings) >= 2 and harbour_mesh.boundary.is_valid


def test_the_default_is_adaptive_and_the_paper_stays_selectable(sample_xyz, harbour_mesh):
    paper = generate_mesh(sample_xyz, boundary_method="chetn")
    assert len(paper.rings) == 1
    assert domain(paper).contains(shapely.Point(500, 1400)), "the paper's method webs the island"
    assert len(harbour_mesh.rings) > len(paper.rings)


def test_separate_water_bodies_are_separate_polygons():
    rng = np.random.default_rng(2)
    west = rng.random((800, 2)) * 500
    east = rng.random((800, 2)) * 500 + [1500, 0]
    xyz = np.column_stack([np.vstack([west, east]), np.ones(1600)])
    mesh = generate_mesh(xyz)
    assert mesh.boundary.geom_type == "MultiPolygon" and len(mesh.boundary.geoms) == 2
    assert mesh.dropped_rows.size == 0 and bow_ties(mesh) == 0
    gap = shapely.box(600, 0, 1400, 500)
    assert shapely.intersection(domain(mesh), gap).area == 0


@pytest.mark.parametrize("case, floor", [("synthetic harbour", 0.99), ("synthetic pinched", 0.99),
                                         ("synthetic survey lines", 0.96), ("synthetic uniform random", 0.97)])
def test_synthetic_cases_fit_their_water(case, floor):
    xyz, truth = synthetic.CASES[case]()
    mesh = generate_mesh(xyz)
    assert fit(mesh, truth) >= floor
    assert mesh.dropped_rows.size == 0 and bow_ties(mesh) == 0


def test_the_narrow_channel_stays_and_the_land_strip_is_not_webbed():
    xyz, truth = synthetic.pinched()
    area = domain(generate_mesh(xyz))
    assert area.contains(shapely.Point(800, 300)), "the 40 m channel is meshed"
    strip = shapely.box(100, 605, 1500, 645)
    assert shapely.intersection(area, strip).area < 0.05 * strip.area, "the 50 m land strip is not"


def test_uniform_random_nodes_get_no_hole():
    mesh = generate_mesh(random_xyz(5000, seed=8))
    holes = [r for r in mesh.rings[1:]]
    assert not holes and mesh.dropped_rows.size == 0


def test_a_stray_node_far_out_is_reported_not_joined_by_a_wedge_over_land():
    from automesh.core import scatter as sc

    xyz = np.vstack([random_xyz(2000, seed=1), [[5000.0, 5000.0, 1.0]]])
    mesh = generate_mesh(xyz)
    assert list(mesh.dropped_rows) == [2000] and mesh.dropped_reasons == (sc.ISOLATED,) and bow_ties(mesh) == 0


def test_tightness_moves_the_boundary_and_is_checked(sample_xyz):
    loose = domain(generate_mesh(sample_xyz, tightness=2.0)).area
    tight = domain(generate_mesh(sample_xyz, tightness=0.7)).area
    assert tight < loose
    with pytest.raises(ValueError, match="tightness"):
        generate_mesh(sample_xyz, tightness=10)


def test_carve_keeps_a_node_in_every_triangle_set():
    xy = random_xyz(3000, seed=5)[:, :2]
    triangulation = triangulate(xy)
    keep = carve(xy, triangulation.triangles, neighbours=triangulation.neighbours).keep
    used = np.unique(triangulation.triangles[keep])
    assert used.size == np.unique(triangulation.triangles).size


def test_detect_boundary_on_its_own_matches_the_pipeline(sample_xyz):
    xy = sample_xyz[:, :2]
    alone = detect_boundary(xy - xy.mean(axis=0), "adaptive", polygon_xyz=xy)
    mesh = generate_mesh(sample_xyz, numbering="input")
    assert alone.polygon.equals(mesh.boundary)
    found = find_boundary(sample_xyz)
    assert found.polygon.equals(mesh.boundary)
    assert [r.tolist() for r in found.rings] == [mesh.node_rows[r].tolist() for r in mesh.rings]
    z = shapely.get_coordinates(found.polygon.exterior, include_z=True)[:, 2]
    np.testing.assert_array_equal(z, sample_xyz[np.r_[found.rings[0], found.rings[0][:1]], 2],
                                  "the polygon's z comes from its ring nodes")


def test_a_stray_sounding_far_from_the_survey_is_dropped_as_isolated_not_joined_by_a_wedge():
    from automesh.core import scatter as sc
    from automesh.core.topology import signed_areas

    x, y = np.meshgrid(np.arange(0, 300, 10.0), np.arange(0, 300, 10.0))
    rng = np.random.default_rng(4)
    xy = np.column_stack([x.ravel(), y.ravel()]) + rng.normal(0, 1.0, (x.size, 2))
    stray = np.array([[600.0, 150.0]])
    xyz = np.column_stack([np.vstack([xy, stray]), np.full(x.size + 1, 3.0)])
    mesh = generate_mesh(xyz)
    assert list(mesh.dropped_rows) == [x.size] and mesh.dropped_reasons == (sc.ISOLATED,)
    area = signed_areas(mesh.nodes[:, :2], mesh.triangles)
    assert np.sqrt(4 * area.max() / np.sqrt(3)) < 30.0  # no element bigger than three spacings


def _lone_track(start, heading, seed: int, length: float = 3000.0, along: float = 2.6) -> np.ndarray:
    """``(k, 2)``: one survey line up a channel, a sounding every ``along`` metres from ``start``,
    meandering 15 m either side, with 0.3 m of GPS noise."""
    rng = np.random.default_rng(seed)
    s = np.arange(0.0, length, along)
    d = np.asarray(heading, float) / np.hypot(*heading)
    normal = np.array([-d[1], d[0]])
    offset = 15.0 * np.sin(s / 150.0) + rng.normal(0, 0.3, s.size)
    return np.asarray(start) + s[:, None] * d + offset[:, None] * normal + rng.normal(0, 0.3, (s.size, 2))


def test_lone_tracks_whose_ends_face_each_other_across_land_are_not_joined_by_a_wedge():
    """Three channels, each surveyed by one line, ending 2.2 km apart (the Coos Bay survey): the
    only well-shaped triangles of a line are the zigzags of its noise and the one joining the
    ends, so most nodes near an end had an element across the land and it was kept (1.4 km²)."""
    from automesh.core import scatter as sc
    from automesh.core.topology import signed_areas

    ends = [(0.0, 0.0), (2200.0, 0.0), (1100.0, -1900.0)]
    headings = [(-1.0, 0.3), (1.0, 0.2), (0.1, -1.0)]
    xy = np.vstack([_lone_track(end, heading, seed) for seed, (end, heading) in enumerate(zip(ends, headings))])
    mesh = generate_mesh(np.column_stack([xy, np.full(len(xy), 3.0)]))
    assert signed_areas(mesh.nodes[:, :2], mesh.triangles).max() < 500.0  # a line's slivers only
    assert mesh.dropped_rows.size <= 3 and set(mesh.dropped_reasons) <= {sc.ISOLATED}
    assert bow_ties(mesh) == 0


def test_survey_lines_with_dense_soundings_mesh_the_water_between_them():
    """Lines 40 m apart with a sounding every 2 m: most soundings hide in a line's noise (no
    Delaunay edge to the next line) and kept a spacing of a few metres, so slits opened between
    the lines and line ends were joined across capes (iou 0.9794, web 0.0071)."""
    xyz, water = synthetic.oblique_survey(30.0, 40.0, 2.0)
    mesh = generate_mesh(xyz)
    area = domain(mesh)
    assert fit(mesh, water) >= 0.99
    assert shapely.area(shapely.difference(area, water)) <= 0.005 * water.area
    assert bow_ties(mesh) == 0


@pytest.mark.parametrize("angle, along", [(15.0, 5.0), (30.0, 2.0)])
def test_no_repair_joins_line_ends_across_a_cape_with_slivers(angle, along):
    """Lines 60 m apart meeting the shore: the nodes at the line ends beside a cape were given
    back their best triangle, slivers 500-650 m long to a track beyond the cape, small enough in
    area to pass as repairs (web 0.0018 and 0.0064 of the water)."""
    from automesh.core import scatter as sc

    xyz, water = synthetic.oblique_survey(angle, 60.0, along)
    mesh = generate_mesh(xyz)
    assert shapely.area(shapely.difference(domain(mesh), water)) <= 0.0005 * water.area
    assert mesh.dropped_rows.size <= 2 and set(mesh.dropped_reasons) <= {sc.ISOLATED}
    assert bow_ties(mesh) == 0


def test_cross_sections_too_far_apart_put_no_wedges_over_the_land():
    """Sections 100 m apart with a sounding every metre (the 30-spacing cap carves some water
    between them away) used to be mended with fans of slivers across the bends (web 0.52 of the
    water); a bank node left alone is reported isolated instead."""
    from automesh.core import scatter as sc

    xyz, water = synthetic.river_sections(100.0, 1.0)
    mesh = generate_mesh(xyz)
    assert shapely.area(shapely.difference(domain(mesh), water)) < 0.01 * water.area
    assert set(mesh.dropped_reasons) <= {sc.ISOLATED} and bow_ties(mesh) == 0


def test_a_river_one_node_spacing_wide_keeps_its_channel_and_webs_no_land():
    xyz, water = synthetic.narrow_river(1.0)
    mesh = generate_mesh(xyz)
    domain = shapely.union_all(shapely.polygons(mesh.nodes[mesh.triangles][:, :, :2]))
    assert shapely.area(shapely.difference(domain, water)) < 0.001 * water.area
    assert shapely.area(shapely.difference(water, domain)) < 0.001 * water.area


@pytest.mark.parametrize("section, along", [(50.0, 2.0), (100.0, 5.0), (25.0, 10.0)])
def test_a_river_surveyed_by_cross_sections_is_meshed_bank_to_bank(section, along):
    """Sections 2.5 to 40 soundings apart (the range the README says the default handles; those
    further apart are a known failure) mesh the water between them, round the bends. At 25 m
    and 10 m the first two rows along each bank pass for a levee, and stay as water because
    removing them strands the bank's nodes (iou 0.57 before the repairs' last resort, 0.83
    before that rule)."""
    xyz, water = synthetic.river_sections(section, along)
    mesh = generate_mesh(xyz)
    assert fit(mesh, water) >= 0.999
    assert mesh.dropped_rows.size == 0 and bow_ties(mesh) == 0


def _levee_between_two_waters(stagger: float):
    """Two rows of nodes 24 m apart, 60 m along each (the banks of a levee), ``stagger`` of the
    spacing apart along it, and water meshed at 60 m beyond each bank."""
    rng = np.random.default_rng(5)
    along = np.arange(0.0, 3000.0, 60.0)
    banks = [np.column_stack([along, np.zeros_like(along)]),
             np.column_stack([along + stagger * 60.0, np.full_like(along, 24.0)])]
    gx, gy = np.meshgrid(np.arange(0.0, 3000.0, 60.0), np.arange(60.0, 600.0, 55.0))
    water = np.column_stack([gx.ravel(), gy.ravel()]) + rng.uniform(-8, 8, (gx.size, 2))
    xy = np.vstack([*banks, water * [1, -1] + [30, 0], water + [0, 24.0 - 10.0]])
    return xy


@pytest.mark.parametrize("stagger", [0.5, 0.3])
def test_a_levee_between_two_waters_is_opened_as_land(stagger):
    # Its triangles are thin caps whose bank edges face water on both sides: the nearest node
    # across is 30-40 m away, more than the banks' 24 m, so only the chain of caps finds it.
    xy = _levee_between_two_waters(stagger)
    tri = triangulate(xy)
    keep = carve(xy, tri.triangles, neighbours=tri.neighbours).keep
    centroid = xy[tri.triangles].mean(axis=1)
    on_levee = (centroid[:, 1] > 0) & (centroid[:, 1] < 24) & (centroid[:, 0] > 200) & (centroid[:, 0] < 2800)
    off = np.abs(centroid[:, 1] - 12)
    beside = (off > 40) & (off < 400) & (centroid[:, 0] > 300) & (centroid[:, 0] < 2700)
    assert on_levee.sum() > 80
    assert keep[on_levee].mean() < 0.05
    assert keep[beside].all()


def test_a_survey_of_close_tracks_is_no_levee():
    # Needles between tracks 40 m apart, a sounding every 5 m: thin, but their long edges face
    # other needles, so no chain: the water between the tracks stays.
    rng = np.random.default_rng(9)
    x, y = np.meshgrid(np.arange(0.0, 2000.0, 5.0), np.arange(0.0, 800.0, 40.0))
    xy = np.column_stack([x.ravel(), y.ravel()]) + rng.normal(0, 0.8, (x.size, 2))
    tri = triangulate(xy)
    keep = carve(xy, tri.triangles, neighbours=tri.neighbours).keep
    centroid = xy[tri.triangles].mean(axis=1)
    inner = (centroid[:, 0] > 100) & (centroid[:, 0] < 1900) & (centroid[:, 1] > 60) & (centroid[:, 1] < 700)
    assert keep[inner].all()


@pytest.mark.parametrize("width, meshed_share", [(0.4, 0.18), (0.25, 0.66)])
def test_the_synthetic_levee_stays_land_and_the_water_beside_it_water(width, meshed_share):
    # Meshed share of the levee: 0.12 and 0.62; 0.23 and 0.71 without the second look at the
    # chains after the carving, 0.5 at 0.4 wide without the chains.
    xyz, water = synthetic.levee(60.0, width)
    meshed = domain(generate_mesh(xyz))
    wall = shapely.difference(water.buffer(30).buffer(-30), water)  # the closing fills the notch
    assert shapely.area(shapely.intersection(meshed, wall)) < meshed_share * wall.area
    assert shapely.area(shapely.difference(water, meshed)) < 0.003 * water.area  # 0.0094 without the chains


def test_the_second_look_at_levees_opens_no_holes_in_a_random_scatter():
    # The voids of a random scatter make chains of caps facing kept big triangles here and there;
    # only strips touching a removed triangle are levees (without that: 6 rings, 3 holes more).
    xyz, _ = synthetic.CASES["synthetic uniform random"]()
    assert len(generate_mesh(xyz).rings) <= 3


def _hole_share_meshed(mesh, hole):
    return shapely.area(shapely.intersection(domain(mesh), hole)) / hole.area


def test_islands_three_elements_wide_open_in_a_regular_mesh():
    # Their fill triangles are under the island seeds' 2.5 spacings long; in a regular scatter
    # the void stands out all the same (before: only the islands five elements wide opened).
    xyz, water = synthetic.archipelago()
    mesh = generate_mesh(xyz)
    holes = [shapely.Polygon(ring.coords) for ring in water.interiors]
    wide = [hole for hole in holes if np.sqrt(hole.area / np.pi) * 2 > 2.5 * 40.0]
    assert len(wide) == 8
    assert all(_hole_share_meshed(mesh, hole) < 0.5 for hole in wide)
    assert mesh.dropped_rows.size == 0 and bow_ties(mesh) == 0


def _lattice(count=60, spacing=10.0, jitter=0.1, seed=5):
    """``(count^2, 2)``: a triangular lattice, jittered by ``jitter`` spacings (normal)."""
    rng = np.random.default_rng(seed)
    column, row = np.meshgrid(np.arange(count), np.arange(count))
    xy = np.column_stack([(column + 0.5 * (row % 2)).ravel(), (row * np.sqrt(3) / 2).ravel()]) * spacing
    return xy + rng.normal(0.0, jitter * spacing, xy.shape), (column.ravel() % 6 == 3) & (row.ravel() % 6 == 3)


@pytest.mark.parametrize("jitter", [0.0, 0.1, 0.25])
def test_nodes_missing_from_a_regular_grid_leave_no_holes(jitter):
    # Each leaves a void two spacings wide (a disk of one spacing's radius), which is water.
    xy, every_sixth = _lattice(jitter=jitter)
    single = xy[~every_sixth]
    assert every_sixth.sum() == 100
    assert len(generate_mesh(np.column_stack([single, np.ones(single.shape[0])])).rings) == 1


@pytest.mark.parametrize("jitter", [0.0, 0.1])
def test_a_void_four_spacings_wide_in_a_regular_grid_is_an_island(jitter):
    xy, _ = _lattice(jitter=jitter)
    centre = xy.mean(axis=0)
    seven = np.argsort(np.hypot(*(xy - centre).T))[:7]
    island = np.delete(xy, seven, axis=0)
    mesh = generate_mesh(np.column_stack([island, np.ones(island.shape[0])]))
    assert len(mesh.rings) == 2 and not domain(mesh).contains(shapely.Point(*centre))
    assert mesh.dropped_rows.size == 0 and bow_ties(mesh) == 0


def test_a_gap_in_survey_tracks_is_not_taken_for_an_island():
    # Tracks 40 m apart, a sounding every 5 m, two neighbouring tracks broken for 80 m: between
    # survey tracks a void that size is no sign of land (the regular-scatter rule stays out).
    along = np.arange(0.0, 1000.0, 5.0)
    tracks = [np.column_stack([along, np.full(along.size, 40.0 * k)]) for k in range(20)]
    for k in (9, 10):
        tracks[k] = tracks[k][(along < 460.0) | (along > 540.0)]
    xy = np.vstack(tracks)
    tri = triangulate(xy)
    centre = xy.mean(axis=0)

    def gap_is_water(thresholds) -> bool:
        keep = carve(xy - centre, tri.triangles, neighbours=tri.neighbours, thresholds=thresholds).keep
        return shapely.union_all(shapely.polygons(xy[tri.triangles[keep]])).contains(shapely.Point(500.0, 380.0))

    assert gap_is_water(DEFAULT_THRESHOLDS)
    every_node_regular = replace(DEFAULT_THRESHOLDS, islands=replace(DEFAULT_THRESHOLDS.islands, quiet_nearest=0.0))
    assert not gap_is_water(every_node_regular)
