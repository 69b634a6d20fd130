"""Each rule of the adaptive boundary on its own, on a few hundred hand-placed nodes, with its
thresholds passed in: the default finds what the rule is for, and thresholds that rule it out
find nothing."""

from dataclasses import replace

import numpy as np
import pytest

from automesh.core.boundary.adaptive import carve_context
from automesh.core.boundary.adaptive.islands import IslandThresholds, island_seeds, quiet_islands
from automesh.core.boundary.adaptive.levees import LeveeThresholds, levee_shapes, levee_strips, stranded_strips
from automesh.core.boundary.adaptive.repair import RepairThresholds, repair, too_large_for_repair
from automesh.core.boundary.adaptive.too_big import TooBigThresholds, too_big
from automesh.core.progress import as_progress
from automesh.core.spacing import SPACING
from automesh.core.topology import boundary_edges_of
from automesh.core.triangulate import triangulate


def grid(columns: int, rows: int, spacing: float = 10.0) -> np.ndarray:
    x, y = np.meshgrid(np.arange(columns) * spacing, np.arange(rows) * spacing)
    return np.column_stack([x.ravel(), y.ravel()])


def context_of(xy: np.ndarray, thresholds=SPACING):
    tri = triangulate(xy)
    return carve_context(xy - xy.mean(axis=0), tri.triangles, tri.neighbours, thresholds=thresholds)


def centroids(context) -> np.ndarray:
    return context.xy[context.triangles].mean(axis=1)  # centred coordinates


def in_box(points: np.ndarray, box) -> np.ndarray:
    west, south, east, north = box
    return (points[:, 0] > west) & (points[:, 0] < east) & (points[:, 1] > south) & (points[:, 1] < north)


def test_spacing_on_survey_tracks_is_the_distance_between_them():
    # Tracks 40 m apart with a sounding every 4 m, 1 m of GPS noise across them (whose zigzags
    # make small well-shaped triangles): the spacing is the track spacing, unless the next track
    # must be further than 20 sounding spacings away to count.
    along = np.arange(0.0, 400.0, 4.0)
    noise = np.random.default_rng(3).normal(0.0, 1.0, (6, along.size))
    xy = np.vstack([np.column_stack([along + (k % 2) * 1.3, 40.0 * k + noise[k]]) for k in range(6)])
    inner = in_box(xy, (40, 30, 360, 170))
    spacing = context_of(xy).spacing.spacing
    assert spacing[inner].min() > 0.9 * 40.0 and spacing[inner].max() < 1.05 * 40.0
    spacing = context_of(xy, replace(SPACING, track_min_anisotropy=20.0)).spacing.spacing
    assert np.median(spacing[inner]) < 0.6 * 40.0


def test_too_big_finds_the_void_and_only_it():
    xy = grid(20, 20)
    void = in_box(xy, (55, 55, 125, 125))
    context = context_of(xy[~void])
    centre = centroids(context) + xy[~void].mean(axis=0)
    found = too_big(context, TooBigThresholds())
    assert found[in_box(centre, (65, 65, 115, 115))].all() and not found[~in_box(centre, (50, 50, 130, 130))].any()
    assert not too_big(context, TooBigThresholds(radius=10.0, edge=10.0)).any()
    assert too_big(context, TooBigThresholds().tightened(0.2)).all(), "tightness scales both"


def test_island_seeds_are_groups_of_long_triangles():
    xy = grid(20, 20)
    void = in_box(xy, (45, 45, 145, 145))
    context = context_of(xy[~void])
    seeds = island_seeds(context, IslandThresholds())
    assert seeds.any() and not seeds[~in_box(centroids(context) + xy[~void].mean(axis=0), (40, 40, 150, 150))].any()
    assert not island_seeds(context, IslandThresholds(seed_triangles=10_000)).any()


def _levee(gap: float = 3.0) -> np.ndarray:
    """Water grids of 10 m on both sides of two bank rows ``gap`` apart, the banks' nodes 10 m
    along and staggered by half of that."""
    water = grid(30, 8)
    banks = [np.column_stack([np.arange(30) * 10.0, np.zeros(30)]),
             np.column_stack([np.arange(30) * 10.0 + 5.0, np.full(30, gap)])]
    return np.vstack([water - [0, 80.0], *banks, water + [0, gap + 10.0]])


def test_levee_strips_are_the_thin_triangles_between_two_close_banks():
    xy = _levee()
    context = context_of(xy)
    th = LeveeThresholds()
    centre = centroids(context) + xy.mean(axis=0)
    between = in_box(centre, (10, 0, 280, 3.0))
    big = too_big(context, TooBigThresholds())
    strips = levee_strips(context, th, levee_shapes(context, th), big)
    assert between.sum() > 40 and strips[between].mean() > 0.9
    assert not strips[np.abs(centre[:, 1] - 1.5) > 5].any(), "the water on both sides stays"
    assert not levee_strips(context, replace(th, strip_triangles=10_000), levee_shapes(context, th), big).any()


def test_a_removed_strip_along_a_shore_is_stranded_and_one_inside_is_not():
    xy = grid(30, 10)
    context = context_of(xy)
    centre = centroids(context) + xy.mean(axis=0)
    along_shore = centre[:, 1] < 10  # the outer row of triangles
    inside = (centre[:, 1] > 40) & (centre[:, 1] < 50)
    th = LeveeThresholds()
    for removed, expected in ((along_shore, True), (inside, False)):
        keep = ~removed
        assert stranded_strips(context, th, removed, keep)[removed].all() == expected
    assert not stranded_strips(context, replace(th, stranded=0.99), along_shore, ~along_shore).any()


def _lattice(count: int = 30, spacing: float = 10.0) -> np.ndarray:
    column, row = np.meshgrid(np.arange(count), np.arange(count))
    xy = np.column_stack([(column + 0.5 * (row % 2)).ravel(), (row * np.sqrt(3) / 2).ravel()]) * spacing
    return xy + np.random.default_rng(5).normal(0.0, 1.0, xy.shape)


def test_quiet_islands_open_a_void_of_a_regular_scatter():
    xy = _lattice()
    centre = xy.mean(axis=0)
    kept = np.delete(xy, np.argsort(np.hypot(*(xy - centre).T))[:7], axis=0)
    context = context_of(kept)
    void = np.hypot(*(centroids(context) + kept.mean(axis=0) - centre).T) < 30.0
    candidates = too_big(context, TooBigThresholds()) & void
    assert candidates.sum() >= 3
    assert quiet_islands(context, IslandThresholds(), candidates)[candidates].all()
    assert not quiet_islands(context, IslandThresholds(quiet_radius=5.0), candidates).any()
    assert not quiet_islands(context, IslandThresholds(quiet_rate=0.0), candidates).any()


def _bow_ties(context, keep) -> int:
    edges = boundary_edges_of(context.triangles, context.neighbours, keep)
    return int((np.bincount(edges.ravel(), minlength=context.n) > 2).sum())


def _repaired(context, keep):
    nothing = np.zeros_like(keep)
    return repair(context, RepairThresholds(), keep.copy(), nothing, nothing, as_progress(None))


def test_repair_mends_a_bow_tie():
    # Two blocks of nodes sharing the corner node (50, 50); the triangles filling the gaps
    # between them are removed.
    block = grid(6, 6)
    xy = np.unique(np.vstack([block, block + 50.0]), axis=0)
    context = context_of(xy)
    centre = centroids(context) + xy.mean(axis=0)
    keep = in_box(centre, (-1, -1, 50, 50)) | in_box(centre, (50, 50, 101, 101))
    assert _bow_ties(context, keep) == 1
    repaired, isolated = _repaired(context, keep)
    assert _bow_ties(context, repaired) == 0 and isolated.size == 0
    area = context.shapes.area
    assert area[repaired != keep].sum() < 0.15 * area[keep].sum(), "a mend of a few triangles, not the gaps filled"
    assert np.unique(context.triangles[repaired]).size == context.n


def test_repair_gives_a_node_left_in_no_triangle_its_best_one_back():
    xy = grid(12, 12)
    context = context_of(xy)
    node = int(np.flatnonzero((xy[:, 0] == 50) & (xy[:, 1] == 50))[0])
    keep = ~(context.triangles == node).any(axis=1)
    repaired, isolated = _repaired(context, keep)
    assert (repaired[(context.triangles == node).any(axis=1)]).any() and isolated.size == 0
    assert _bow_ties(context, repaired) == 0


@pytest.mark.parametrize("max_size, expected", [(RepairThresholds().max_size, 0), (0.1, "all")])
def test_too_large_for_repair_follows_its_limit(max_size, expected):
    context = context_of(grid(8, 8))
    keep = np.ones(context.triangles.shape[0], dtype=bool)
    found = too_large_for_repair(context, RepairThresholds(max_size=max_size), keep)
    assert (found.sum() == 0) if expected == 0 else found.all()
