"""The benchmarks' own measures, where a mistake would misreport a method."""

import sys
from pathlib import Path

import numpy as np
import shapely
import synthetic

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
import bench_robustness  # noqa: E402


def test_an_island_counts_as_wide_by_the_spacing_of_the_nodes_on_its_shore():
    # The archipelago's islands are 0.5 to 5 elements of 40 m wide, four of each; its polygons
    # have 64 vertices a ring, many more than the shore nodes on it.
    xyz, water = synthetic.archipelago()
    wide = bench_robustness.wide_islands(water, xyz[:, :2])
    diameters = sorted(round(2 * np.sqrt(hole.area / np.pi) / 40.0) for hole in wide)
    assert diameters == [3] * 4 + [5] * 4


def test_a_human_mesh_island_is_wide_by_the_distance_between_its_ring_nodes():
    # An island 120 m across: four elements of its ring nodes 30 m apart, not two of 60 m.
    outer = np.array([[-400.0, -400.0], [400.0, -400.0], [400.0, 400.0], [-400.0, 400.0]])
    for count, wide in ((13, 1), (6, 0)):
        angle = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
        ring = np.column_stack([60.0 * np.cos(angle), 60.0 * np.sin(angle)])
        water = shapely.Polygon(outer, [ring[::-1]])
        assert len(bench_robustness.wide_islands(water, np.vstack([outer, ring]))) == wide


def test_a_bridge_joins_nodes_far_apart_through_the_water_and_noise_past_the_outline_is_none():
    # Two basins 100 m wide parted by a strip of land 20 m wide, joined at the far end: a web
    # element across the strip is a bridge; one whose third node lies past the outline (survey
    # noise) is judged on its two nodes in the water only.
    water = shapely.union_all([shapely.box(0, 0, 1000, 100), shapely.box(0, 120, 1000, 220),
                               shapely.box(900, 100, 1000, 120)])
    xs = np.arange(0.0, 1001.0, 20.0)
    xy = np.vstack([np.column_stack([xs, np.full(xs.size, y)]) for y in (0.0, 50.0, 100.0, 120.0, 170.0, 220.0)]
                   + [[[500.0, -3.0]]])
    truth = bench_robustness.truth_mesh(xy, water)
    row = {y: np.flatnonzero(xy[:, 1] == y) for y in (0.0, 100.0, 120.0)}
    across = np.array([[row[100.0][10], row[100.0][11], row[120.0][10]]])  # centroid on the land strip
    assert bench_robustness.bridges(xy, across, water, truth) == 1
    noise = xy.shape[0] - 1  # 3 m below the shore row at y = 0
    sliver = np.array([[row[0.0][25], noise, row[0.0][24]]])
    assert bench_robustness.bridges(xy, sliver, water, truth) == 0
