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
