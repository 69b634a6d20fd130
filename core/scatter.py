"""Step 1 of CHETN-VI-47: read a depth-node scatter set.

The scatter set is the input ``xyz (n, 3) float64`` with its CRS. Validation raises
``ValueError`` for what no mesh can be made from (wrong shape, non-finite or absurd x/y, fewer
than three distinct points, all points on one line). Nodes that are individually unusable are not
an error: they are set aside with a reason from :data:`DROP_REASONS` and reported as dropped.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from .boundary.adaptive.repair import RepairThresholds
from .rows import row_all, row_any

# The one vocabulary of reasons a node can be dropped for. Messages name the fix where one exists.
DUPLICATE = "duplicate position (an earlier node has exactly the same x and y)"
NO_DEPTH = "no depth (z is missing or not a finite number)"
NO_GEOMETRY = "no geometry (null, empty or non-finite point)"
COINCIDENT = "coincides with another node to within rounding (left out by the triangulation)"
DEGENERATE = "only in zero-area elements (nodes on one line)"
NO_ELEMENT = "in no element after filtering (every element it belonged to was outside the boundary)"
OUTSIDE_BOUNDARY = "outside the boundary polygon"
ON_LAND = "on land (inside LAND or outside WATER)"
OUTSIDE_EXTENT = "outside the model area (EXTENT)"
CROSSES_LAND = "its elements crossed land (each more than 1% on land, past the shoreline)"
ISOLATED = (f"isolated: its only elements would cross land (each is over {RepairThresholds.max_size:g} times the "
            "spacing round it)")
DROP_REASONS = (
    DUPLICATE,
    NO_DEPTH,
    NO_GEOMETRY,
    COINCIDENT,
    DEGENERATE,
    NO_ELEMENT,
    OUTSIDE_BOUNDARY,
    ON_LAND,
    OUTSIDE_EXTENT,
    CROSSES_LAND,
    ISOLATED,
)

# Coordinates beyond this are not positions on Earth in any linear unit: usually a wrong CRS or
# a sentinel value. Squaring them in geometry code would overflow.
MAX_ABS_COORDINATE = 1e10


@dataclass(frozen=True)
class ScatterSet:
    """A validated scatter set.

    ``xyz (n, 3) float64``: the nodes as given. ``usable (k,) int64``: ascending indices of the
    nodes that go on to meshing (finite z, first of any duplicate position). ``dropped (d,)``
    with ``dropped_reasons`` (d strings): the rest. ``crs`` is an authority id or WKT.
    """

    xyz: np.ndarray
    usable: np.ndarray
    dropped: np.ndarray
    dropped_reasons: tuple
    crs: Optional[str] = None

    @property
    def usable_xy(self) -> np.ndarray:
        """``(k, 2)`` coordinates of the usable nodes."""
        return self.xyz[self.usable, :2]


def as_xyz(xyz) -> np.ndarray:
    """``xyz`` as a C-contiguous ``(n, 3) float64`` array, or a ``ValueError`` saying what is wrong."""
    try:
        array = np.asarray(xyz, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(
            f"the scatter set must be numbers: an (n, 3) array of x, y, z ({error})"
        ) from None
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(
            f"the scatter set must be an (n, 3) array of x, y, z; got shape {array.shape}. "
            "Pass one row per node with its x, y and depth."
        )
    if array.shape[0] == 0:
        raise ValueError("the scatter set is empty; give at least three nodes with x, y and depth")
    return np.ascontiguousarray(array)


def _rows(mask: np.ndarray, limit: int = 5) -> str:
    rows = np.flatnonzero(mask)
    shown = ", ".join(str(int(r)) for r in rows[:limit])
    more = f" and {rows.size - limit} more" if rows.size > limit else ""
    return f"{shown}{more}"


def validate_xy(xy: np.ndarray) -> None:
    """Raise ``ValueError`` unless every x and y is finite and of a plausible size."""
    bad = ~row_all(np.isfinite(xy))
    if bad.any():
        raise ValueError(
            f"{int(bad.sum())} node(s) have a non-finite x or y (rows {_rows(bad)}, 0-based); "
            "remove them or fix their coordinates"
        )
    huge = row_any(np.abs(xy) > MAX_ABS_COORDINATE)
    if huge.any():
        raise ValueError(
            f"{int(huge.sum())} node(s) have |x| or |y| above {MAX_ABS_COORDINATE:g} "
            f"(rows {_rows(huge)}, 0-based); these are not map coordinates: check the CRS and "
            "remove placeholder values"
        )


def first_of_duplicates(xy: np.ndarray, candidates: np.ndarray) -> tuple:
    """Split ``candidates`` (ascending indices into ``xy (n, 2)``) into ``(kept, duplicates)``:
    the first index of every distinct position, and the later ones. Positions are sorted by a
    hash of their bits (one integer sort, 0.1 s at a million nodes against 0.4 s for sorting
    them as pairs); only the few with a hash in common are compared as pairs."""
    pts = xy[candidates] + 0.0  # -0.0 becomes 0.0: equal positions, equal bits
    key = _mixed(_mixed(pts[:, 0].view(np.uint64)) ^ pts[:, 1].view(np.uint64))
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    shared = np.zeros(order.size, dtype=bool)
    same = sorted_key[1:] == sorted_key[:-1]
    shared[1:] |= same
    shared[:-1] |= same
    is_duplicate = np.zeros(candidates.size, dtype=bool)
    rows = np.sort(order[shared])
    if rows.size:
        is_duplicate[rows] = _later_of_equal(pts[rows])
    return candidates[~is_duplicate], candidates[is_duplicate]


def _mixed(bits: np.ndarray) -> np.ndarray:
    """``(n,) uint64``: splitmix64's finaliser of ``bits (n,) uint64``, every bit mixed into every
    other (coordinates have long runs of zero bits)."""
    z = bits ^ (bits >> np.uint64(30))
    z = z * np.uint64(0xBF58476D1CE4E5B9)
    z ^= z >> np.uint64(27)
    z *= np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def _later_of_equal(pts: np.ndarray) -> np.ndarray:
    """``(k,) bool``: the rows of ``pts (k, 2)`` at the position of an earlier row."""
    order = np.lexsort((np.arange(pts.shape[0]), pts[:, 1], pts[:, 0]))
    sorted_pts = pts[order]
    same_as_previous = np.zeros(order.size, dtype=bool)
    same_as_previous[1:] = row_all(sorted_pts[1:] == sorted_pts[:-1])
    later = np.zeros(order.size, dtype=bool)
    later[order] = same_as_previous
    return later


def check_not_collinear(xy: np.ndarray) -> None:
    """Raise ``ValueError`` if ``xy (k, 2)`` (distinct points) has fewer than 3 or all on one line."""
    if xy.shape[0] < 3:
        raise ValueError(
            f"only {xy.shape[0]} distinct node(s) with a depth; a mesh needs at least three "
            "nodes that are not on one line"
        )
    origin = xy[0]
    offsets = xy - origin
    far = offsets[np.argmax(np.einsum("ij,ij->i", offsets, offsets))]
    length = float(np.hypot(*far))
    cross = np.abs(far[0] * offsets[:, 1] - far[1] * offsets[:, 0])
    # Relative tolerance: distance from the line below 1e-10 of the set's length is "on it".
    if length == 0.0 or float(cross.max()) <= 1e-10 * length * length:
        raise ValueError(
            "all nodes lie on one straight line, so they enclose no area; a mesh needs nodes "
            "spread in two directions (check that x and y are not the same field)"
        )


def read_scatter_set(
    xyz, *, crs: Optional[str] = None) -> ScatterSet:
    """Step 1: validate ``xyz (n, 3)`` and set aside nodes without a depth or repeated positions."""
    array = as_xyz(xyz)
    validate_xy(array[:, :2])
    has_depth = np.isfinite(array[:, 2])
    no_depth = np.flatnonzero(~has_depth)
    if no_depth.size == array.shape[0]:
        raise ValueError(
            "no node has a depth (every z is missing or not a number); choose the field that "
            "holds the depths, or give the points a Z value"
        )
    kept, duplicates = first_of_duplicates(array[:, :2], np.flatnonzero(has_depth))
    check_not_collinear(array[kept, :2])
    dropped = np.concatenate([no_depth, duplicates])
    reasons: Sequence[str] = [NO_DEPTH] * no_depth.size + [DUPLICATE] * duplicates.size
    order = np.argsort(dropped, kind="stable")
    return ScatterSet(
        xyz=array,
        usable=kept,
        dropped=dropped[order].astype(np.int64),
        dropped_reasons=tuple(reasons[i] for i in order),
        crs=crs,
    )
