"""How good a model-ready mesh is, in the terms a modeller checks: element shape, size against
the size asked for, grading, elements across channels, fit to the detected boundary and the
depths at the soundings. Used by the benchmark and the tests; every figure is measured on the
mesh, none is taken from the mesher's own word."""

from __future__ import annotations

from typing import Dict, Optional

import numpy as np
import shapely

from ..mesh import Mesh, triangle_quality
from ..topology import triangle_neighbours, unique_edges
from .depths import Locator
from .sizing import channel_disks, widest_covering

# The quality mesh judges an island by the size asked for along its shore; its elements come out
# up to a fifth smaller (Gmsh, then the smoothing), so the report allows that much.
MESHED_OVER_SLACK = 1.25
SHARP_CORNER = 10.0  # degrees: an element this thin is forced where the boundary's own corner is sharper


def element_sizes(xy: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """``(m,)``: the edge of the equilateral triangle of each element's area (m)."""
    area = triangle_quality(xy, triangles)["area"]
    return np.sqrt(4.0 * area / np.sqrt(3.0))


def edge_lengths(xy: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """``(e,)``: the length of every distinct edge."""
    pairs = unique_edges(triangles)
    return np.hypot(*(xy[pairs[:, 0]] - xy[pairs[:, 1]]).T)


def corner_angles(xy: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """``(n,)``: at each node the sum of its elements' angles (360 inside; the water's angle at
    a boundary node)."""
    total = np.zeros(xy.shape[0])
    for k in range(3):
        a, b, c = triangles[:, k], triangles[:, (k + 1) % 3], triangles[:, (k + 2) % 3]
        u, v = xy[b] - xy[a], xy[c] - xy[a]
        angle = np.degrees(np.arctan2(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]), (u * v).sum(axis=1)))
        np.add.at(total, a, angle)
    return total


def shape_report(mesh: Mesh) -> Dict[str, float]:
    """Smallest angles: share >= 25 degrees, count under 10 (and how many of those touch a
    boundary corner sharper than SHARP_CORNER), median."""
    xy, triangles = mesh.nodes[:, :2], mesh.triangles
    angles = triangle_quality(xy, triangles)["min_angle"]
    boundary = np.zeros(xy.shape[0], dtype=bool)
    for ring in mesh.rings:
        boundary[ring] = True
    sharp = boundary & (corner_angles(xy, triangles) < SHARP_CORNER)
    thin = angles < 10.0
    return {"elements": float(triangles.shape[0]), "nodes": float(xy.shape[0]),
            "share_25": float((angles >= 25.0).mean()), "under_10": float(thin.sum()),
            "under_10_at_sharp_corners": float((thin & sharp[triangles].any(axis=1)).sum()),
            "median_angle": float(np.median(angles)), "p1_angle": float(np.percentile(angles, 1))}


def size_report(mesh: Mesh, grading: float) -> Dict[str, float]:
    """Median edge, and the share of neighbouring elements whose sizes differ by at most
    ``grading`` (ratio of the larger to the smaller at most 1 + grading)."""
    xy, triangles = mesh.nodes[:, :2], mesh.triangles
    sizes = element_sizes(xy, triangles)
    neighbours = triangle_neighbours(triangles)
    element, side = np.nonzero(neighbours >= 0)
    other = neighbours[element, side]
    once = element < other
    ratio = np.maximum(sizes[element[once]], sizes[other[once]]) / np.minimum(sizes[element[once]], sizes[other[once]])
    return {"median_edge": float(np.median(edge_lengths(xy, triangles))),
            "graded_pairs": float((ratio <= 1.0 + grading + 1e-9).mean()) if ratio.size else 1.0,
            "p99_neighbour_ratio": float(np.percentile(ratio, 99)) if ratio.size else 1.0}


def channel_report(mesh: Mesh, domain, min_size: float, elements: int = 3) -> Dict[str, float]:
    """Elements across the channels: at the centres of the disks in the water of ``domain``
    (without the water narrower than ``elements`` minimum sizes) that touch its shore at three
    places, the width there (the diameter of the widest such
    disk covering the centre, so a corner or a notch of the shore is not taken for a channel)
    over the size of the element there, where the width is ``elements`` minimum sizes or more.
    The share of those centres with at least ``elements`` across, and the 1st percentile."""
    disks = channel_disks(domain, elements * min_size, 0.5 * min_size)  # channels wider than that
    width = widest_covering(disks.centres, disks, 2.0 * disks.radii, np.inf)
    xy, triangles = mesh.nodes[:, :2], mesh.triangles
    wanted = disks.wet & (width >= elements * min_size)
    element, _ = Locator(xy, triangles).locate(disks.centres[wanted])
    found = element >= 0
    across = width[wanted][found] / element_sizes(xy, triangles)[element[found]]
    if across.size == 0:
        return {"channel_points": 0.0, "share_across": 1.0, "p1_across": float("nan")}
    return {"channel_points": float(across.size), "share_across": float((across >= elements).mean()),
            "p1_across": float(np.percentile(across, 1))}


def fit_report(mesh: Mesh, domain) -> Dict[str, float]:
    """The mesh's boundary against ``domain`` (the detected water): the largest distance from a
    mesh boundary node or edge midpoint to the domain's rings, over the local boundary edge
    (elements), its 99th percentile, the share of the mesh's area outside the domain (the
    slivers between a chord of the resampled shore and a jagged detected one), the elements
    whose centroid is outside it (and how far the furthest centroid is from the shore, in its
    element's size) besides the ones in islands smaller than MIN_PART_ELEMENTS elements (of the
    mesh's size inside them, over MESHED_OVER_SLACK), which the quality mesh meshes over and
    reports on purpose."""
    from .domain import MIN_PART_ELEMENTS

    xy = mesh.nodes[:, :2]
    shore = shapely.boundary(domain)
    shapely.prepare(shore)
    ratios = []
    for ring in mesh.rings:
        a, b = xy[ring], xy[np.roll(ring, -1)]
        h = np.hypot(*(b - a).T)
        local = np.maximum(h, np.roll(h, 1))  # the longer of a node's two boundary edges
        ratios.append(shapely.distance(shore, shapely.points(a)) / local)
        ratios.append(shapely.distance(shore, shapely.points(0.5 * (a + b))) / h)
    ratios = np.concatenate(ratios)
    polygons = shapely.polygons(xy[mesh.triangles])
    outside = shapely.area(shapely.difference(shapely.union_all(polygons), domain))
    centroids = xy[mesh.triangles].mean(axis=1)
    shapely.prepare(domain)
    centred_outside = ~shapely.contains_xy(domain, centroids[:, 0], centroids[:, 1])
    in_small_island = np.zeros(centroids.shape[0], dtype=bool)
    sizes = element_sizes(xy, mesh.triangles)
    out_rows = np.flatnonzero(centred_outside)
    for part in getattr(domain, "geoms", [domain]):
        for ring in part.interiors:
            hole = shapely.Polygon(ring)
            inside = out_rows[shapely.contains_xy(hole, centroids[out_rows, 0], centroids[out_rows, 1])]
            if inside.size and hole.area < MIN_PART_ELEMENTS * (MESHED_OVER_SLACK * float(np.median(sizes[inside]))) ** 2:
                in_small_island[inside] = True
    stray = centred_outside & ~in_small_island
    into_land = shapely.distance(shore, shapely.points(centroids[stray])) / sizes[stray]
    return {"fit_max_elements": float(ratios.max()), "fit_p99_elements": float(np.percentile(ratios, 99)),
            "area_outside": float(outside / shapely.area(polygons).sum()),
            "elements_outside": float(stray.sum()), "outside_max_elements": float(into_land.max(initial=0.0)),
            "elements_in_small_islands": float(in_small_island.sum())}


def bed_at(mesh: Mesh, points: np.ndarray) -> np.ndarray:
    """``(q,)``: the mesh's bed (node z, linear in each element) at ``points (q, 2)``; NaN outside."""
    element, weights = Locator(mesh.nodes[:, :2], mesh.triangles).locate(points)
    out = np.full(points.shape[0], np.nan)
    inside = element >= 0
    out[inside] = (weights[inside] * mesh.nodes[mesh.triangles[element[inside]], 2]).sum(axis=1)
    return out


def depth_report(mesh: Mesh, soundings: np.ndarray, compare: Optional[Mesh] = None) -> Dict[str, float]:
    """At every sounding ``soundings (n, 3)`` inside ``mesh``: RMSE and 99th percentile of the
    absolute difference between the sounding and the mesh's bed; the same for ``compare``
    (another mesh, e.g. a TIN of as many soundings) at the soundings inside both."""
    bed = bed_at(mesh, soundings[:, :2])
    inside = np.isfinite(bed)
    out = {"soundings_inside": float(inside.sum())}
    if compare is not None:
        other = bed_at(compare, soundings[:, :2])
        both = inside & np.isfinite(other)
        error = np.abs(other[both] - soundings[both, 2])
        out.update(compare_rmse=float(np.sqrt((error ** 2).mean())), compare_p99=float(np.percentile(error, 99)))
        inside = both
    error = np.abs(bed[inside] - soundings[inside, 2])
    out.update(rmse=float(np.sqrt((error ** 2).mean())), p99=float(np.percentile(error, 99)))
    return out


__all__ = ["bed_at", "channel_report", "corner_angles", "depth_report", "edge_lengths", "element_sizes",
           "fit_report", "shape_report", "size_report"]
