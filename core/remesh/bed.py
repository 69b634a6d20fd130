"""What a quality mesh reads its sizes and depths from (:class:`Bed`), and where each node's depth
comes from.

Depths come from every source, in order: the soundings (linear on their TIN, or their mean
round a node where the mesh is coarser than the data) wherever they reach; a depth raster (a DEM)
where they do not; the shore level at the shore where neither reaches; between the soundings and
the shore, linear on a TIN of both; beyond all of them, the nearest data. Each node keeps its
source (an index into :data:`..mesh.DEPTH_SOURCES`) and the distance to the nearest data, which
the log sums up and warns about where it is far.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional, Tuple

import numpy as np
import shapely

from ..mesh import (
    ACROSS_GAP,
    DEPTH_SOURCE_NAMES,
    DEPTH_SOURCES,
    NEAREST,
    RASTER,
    SHORE,
    SOUNDINGS_LINEAR,
    SOUNDINGS_MEAN,
)
from ..scatter import CROSSES_LAND, DEGENERATE, ISOLATED, NO_ELEMENT
from ..spacing import data_spacing
from .depths import Locator, node_depths

# Drops of the soundings mesh's own geometry, not of the water: the quality mesh's water may hold them.
READMITTED = (NO_ELEMENT, ISOLATED, DEGENERATE, CROSSES_LAND)
SOUNDINGS_REACH = 1.0  # local sounding spacings: a node this near a sounding takes its depth from the soundings
FAR_ELEMENTS = 5.0  # element sizes from every data point beyond which the log warns that a depth is a guess


@dataclass(frozen=True)
class NodeDepths:
    """Per node, each ``(q,)``: ``depth`` (positive down), ``source`` (an index into
    DEPTH_SOURCES), ``distance`` to the nearest data (m); ``note``: a log line on them;
    ``warning``: one on the nodes far from any data ("" where none is)."""

    depth: np.ndarray
    source: np.ndarray
    distance: np.ndarray
    note: str
    warning: str = ""


@dataclass(frozen=True)
class Bed:
    """What a quality mesh reads its sizes and depths from. ``samples (n, 3)``: x, y and depth
    (positive down) of points of the data, the background of the size function; ``spacing
    (n,)``: their local spacing; ``count``: how many data points there are (the default element
    size is their mean density); ``depths(points (q, 2), element_size (q,), on_shore (q,) bool)``
    -> :class:`NodeDepths` at the new nodes."""

    samples: np.ndarray
    spacing: np.ndarray
    count: int
    depths: Callable[[np.ndarray, np.ndarray, np.ndarray], NodeDepths]


def readmitted_soundings(soundings, water) -> np.ndarray:
    """``(r,)``: indices into ``soundings.dropped_rows`` (a soundings :class:`..mesh.Mesh`) of the
    soundings it dropped for its own geometry (READMITTED: in no element, isolated, on a line,
    their elements across land) that lie in ``water``, where the quality mesh has elements: they
    feed its depths."""
    reasons = np.asarray(soundings.dropped_reasons, dtype=object)
    finite = np.isfinite(soundings.dropped_xyz).all(axis=1) if reasons.size else np.zeros(0, dtype=bool)
    candidate = np.flatnonzero(np.isin(reasons, READMITTED) & finite) if reasons.size else np.zeros(0, np.int64)
    if candidate.size == 0:
        return candidate
    xy = soundings.dropped_xyz[candidate, :2]
    shapely.prepare(water)
    return candidate[shapely.intersects_xy(water, xy[:, 0], xy[:, 1])]


def bed_arrays(soundings, readmitted: np.ndarray, water) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(samples (n, 3), triangles (m, 3), spacing (n,))``: the soundings of the soundings mesh
    (x, y, depth positive down) and the ``readmitted`` ones, their TIN (the soundings mesh's;
    with soundings readmitted, the Delaunay triangles of all of them whose centroid is in
    ``water``) and their local spacing on it."""
    xyz = soundings.nodes
    if readmitted.size:
        xyz = np.vstack([xyz, soundings.dropped_xyz[readmitted]])
    samples = np.column_stack([xyz[:, :2], xyz[:, 2] if soundings.z_is_depth else -xyz[:, 2]])
    triangles = soundings.triangles
    if readmitted.size:
        from ..triangulate import triangulate

        triangles = triangulate(samples[:, :2]).triangles
        centroid = samples[triangles, :2].mean(axis=1)
        shapely.prepare(water)
        triangles = triangles[shapely.intersects_xy(water, centroid[:, 0], centroid[:, 1])]
    return samples, triangles, data_spacing(samples[:, :2], triangles)


def soundings_bed(samples: np.ndarray, triangles: np.ndarray, spacing: np.ndarray, depth_method: str = "auto", *,
                  raster: Optional[Callable[[np.ndarray], np.ndarray]] = None, shore_depth: Optional[float] = None) -> Bed:
    """The :class:`Bed` of soundings ``samples (n, 3)`` (x, y, depth positive down) with their
    TIN ``triangles`` and local ``spacing (n,)``. ``raster(points (q, 2)) -> depth (q,)`` (NaN
    where it has none) and ``shore_depth`` (the depth at the shore, where a shoreline is given)
    fill in where the soundings do not reach; without either, every node takes its depth from
    the soundings as it always did (the nearest triangle's, clipped, just outside their TIN)."""
    locator = Locator(samples[:, :2], triangles)
    layered = raster is not None or shore_depth is not None

    def depths(points: np.ndarray, element_size: np.ndarray, on_shore: np.ndarray) -> NodeDepths:
        distance, nearest = locator.tree.query(points, k=1, workers=-1)
        depth = np.empty(points.shape[0])
        source = np.full(points.shape[0], NEAREST, dtype=np.int8)
        element, weights = locator.locate(points, nearest_vertex=nearest)
        inside = element >= 0
        own = inside | (distance <= SOUNDINGS_REACH * spacing[nearest]) if layered else np.ones_like(inside)
        value, averaged, fed = node_depths(samples, triangles, points[own], element_size[own], spacing, depth_method,
                                           locator=locator, located=(element[own], weights[own]), nearest=nearest[own])
        depth[own] = value
        source[own] = np.where(averaged, SOUNDINGS_MEAN, SOUNDINGS_LINEAR)
        rest = np.flatnonzero(~own)
        if raster is not None and rest.size:
            value = raster(points[rest])
            found = np.isfinite(value)
            depth[rest[found]], source[rest[found]], distance[rest[found]] = value[found], RASTER, 0.0
            rest = rest[~found]
        if shore_depth is not None and rest.size:
            shore = rest[on_shore[rest]]
            depth[shore], source[shore] = shore_depth, SHORE
            rest = rest[~on_shore[rest]]
            if rest.size:
                depth[rest], source[rest], more = _across_the_gap(samples, points, on_shore & (source == SHORE),
                                                                  shore_depth, rest)
                fed = np.union1d(fed, more)
        if rest.size:
            loose = rest[source[rest] == NEAREST]
            depth[loose] = samples[nearest[loose], 2]
        return NodeDepths(depth=depth, source=source, distance=distance,
                          note=_note(source, fed.size, samples.shape[0]), warning=far_warning(source, distance, element_size))

    return Bed(samples=samples, spacing=spacing, count=samples.shape[0], depths=depths)


def _across_the_gap(samples: np.ndarray, points: np.ndarray, shore: np.ndarray, shore_depth: float,
                    rest: np.ndarray):
    """``(depth (r,), source (r,), soundings used)`` of the nodes ``rest`` of ``points`` between
    the soundings and the shore: linear on the Delaunay TIN of the soundings and the ``shore``
    nodes (at ``shore_depth``); NEAREST (the caller's nearest sounding) outside that TIN."""
    from scipy.spatial import Delaunay

    shore_xyz = np.column_stack([points[shore], np.full(int(shore.sum()), shore_depth)])
    known = np.vstack([samples, shore_xyz])
    origin = known[:, :2].mean(axis=0)
    tin = Delaunay(known[:, :2] - origin)  # the triangles across a gap are long: find them exactly
    local = points[rest] - origin
    simplex = tin.find_simplex(local)
    found = simplex >= 0
    transform = tin.transform[simplex[found]]
    partial = np.einsum("qij,qj->qi", transform[:, :2], local[found] - transform[:, 2])
    weights = np.column_stack([partial, 1.0 - partial.sum(axis=1)])
    corners = tin.simplices[simplex[found]]
    depth = np.full(rest.size, np.nan)
    depth[found] = (weights * known[corners, 2]).sum(axis=1)
    source = np.where(found, ACROSS_GAP, NEAREST).astype(np.int8)
    used = corners[weights > 0]
    return depth, source, used[used < samples.shape[0]]


def _note(source: np.ndarray, fed: int, count: int) -> str:
    """The log line of where the nodes' depths came from."""
    counts = np.bincount(source, minlength=len(DEPTH_SOURCES))
    parts = [f"{counts[k]:,} from the {DEPTH_SOURCES[k]}" for k in np.flatnonzero(counts)]
    return "depths: " + ", ".join(parts) + f"; {fed:,} of {count:,} soundings fed the depths"


def far_warning(source: np.ndarray, distance: np.ndarray, element_size: np.ndarray) -> str:
    """A warning on the nodes more than FAR_ELEMENTS elements from any data, or ""."""
    far = distance > FAR_ELEMENTS * element_size
    if not far.any():
        return ""
    kinds = ", ".join(f"{int((source[far] == k).sum()):,} {DEPTH_SOURCE_NAMES[k]}"
                      for k in np.unique(source[far]))
    return (f"{int(far.sum()):,} nodes are more than {FAR_ELEMENTS:g} elements from any data, up to "
            f"{float(distance[far].max()):,.0f} m ({kinds}): their depths are estimates; OUTPUT_NODES shows each "
            "node's source and distance; give a DEPTH_RASTER or more soundings there")
