"""The adaptive boundary: carve the water out of the Delaunay triangulation by local spacing.

The paper traces a boundary and then filters the triangulation. This method works the other way
round: every Delaunay triangle is judged against the node spacing round it, and the boundary is
whatever edges the kept triangles leave. So it finds several water bodies and islands (holes),
follows meshes whose spacing changes by orders of magnitude, and survey lines whose soundings
are close along a line and far across. :func:`carve` runs the rules in this order, one module
each (docs/adaptive-boundary.md tells the method, docs/tuning-log.md how each number was set):

1. Spacing of every node (:mod:`...spacing`), in the :class:`.context.CarveContext`.
2. Too big (:mod:`.too_big`): a triangle much larger than the spacing of its coarsest corner.
3. Levee strips (:mod:`.levees`): the thin triangles between two close rows of nodes.
4. Island seeds (:mod:`.islands`): groups of triangles long for their place.
5. The carving: removal starts at the convex hull, at the island seeds and at the levee
   strips, and spreads to neighbouring triangles that are too big or in a levee strip; along a
   levee strip it runs but not out of it (the triangles beside a levee are judged from the
   outside, as everywhere).
6. A second look at the levees, with the too-big triangles the carving kept counted as water
   (a scatter's gap along a levee's bank made the bank look like a creek's); only strips that
   touch what was removed (a random scatter's voids also make such chains).
7. The islands of a regular scatter (:func:`.islands.quiet_islands`) among the too-big
   triangles the carving kept.
8. Stranded strips: a removed levee strip that left many of its nodes in no triangle lies along
   a shore, and is water again but for its triangles too big for their place.
9. Repairs (:mod:`.repair`): lone removed triangles kept again, every node given a triangle and
   every bow-tie mended, never with a wedge over land; pockets the repairs closed off kept.

``tightness`` (default 1) scales the size rules (too big, island seeds, quiet islands) once, in
:meth:`AdaptiveThresholds.tightened`: below 1 the boundary hugs the nodes more tightly (more
islands open, more risk of cutting narrow water), above 1 it is looser.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Optional, Tuple

import numpy as np

from ...progress import Progress, as_progress
from ...spacing import SPACING, NodeSpacing, SpacingThresholds
from .context import CarveContext, carve_context
from .groups import reached, touching
from .islands import IslandThresholds, island_seeds, quiet_islands
from .levees import LeveeThresholds, levee_shapes, levee_strips, stranded_strips
from .repair import RepairThresholds, refill_specks, repair
from .too_big import TooBigThresholds, too_big

TIGHTNESS_RANGE = (0.2, 5.0)


@dataclass(frozen=True)
class AdaptiveThresholds:
    """Every number of the method, one small dataclass per rule."""

    spacing: SpacingThresholds = SPACING
    too_big: TooBigThresholds = field(default_factory=TooBigThresholds)
    levees: LeveeThresholds = field(default_factory=LeveeThresholds)
    islands: IslandThresholds = field(default_factory=IslandThresholds)
    repair: RepairThresholds = field(default_factory=RepairThresholds)

    def tightened(self, tightness: float) -> AdaptiveThresholds:
        """These thresholds with the size rules scaled by ``tightness``."""
        low, high = TIGHTNESS_RANGE
        if not (low <= float(tightness) <= high):
            raise ValueError(f"tightness must be between {low:g} and {high:g} (1 is the default), not {tightness!r}")
        return replace(self, too_big=self.too_big.tightened(tightness), islands=self.islands.tightened(tightness))


DEFAULT_THRESHOLDS = AdaptiveThresholds()


@dataclass(frozen=True)
class Carving:
    """``keep (m,) bool``: the water triangles; ``isolated (i,)``: the nodes left in no
    triangle because each of theirs would be a wedge over land; ``spacing``: the nodes'
    spacing; ``carved (m,) bool``: the water before the repairs; ``repaired (m,) bool``: the
    triangles the repairs kept again."""

    keep: np.ndarray
    isolated: np.ndarray
    spacing: NodeSpacing
    carved: np.ndarray
    repaired: np.ndarray


def carve(xy: np.ndarray, triangles: np.ndarray, *, tightness: float = 1.0,
          thresholds: AdaptiveThresholds = DEFAULT_THRESHOLDS, progress: Optional[Progress] = None,
          neighbours: Optional[np.ndarray] = None, nearest: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> Carving:
    """The :class:`Carving` of the Delaunay ``triangles (m, 3)`` over ``xy (n, 2)`` (centred
    coordinates). ``nearest``: the nodes' nearest nodes (:func:`...spacing.nearest_nodes`),
    given when ``xy`` is in the canonical spatial order (the pipeline's), else found here.

    Every node of ``triangles`` is in a kept triangle (but the isolated ones), and no node is a
    bow-tie.
    """
    th = thresholds.tightened(tightness)
    progress = as_progress(progress)
    context = carve_context(xy, triangles, neighbours, nearest, th.spacing)        # rule 1
    progress.report(0.3)
    big = too_big(context, th.too_big)                                             # rule 2
    shapes = levee_shapes(context, th.levees)                                      # rule 3
    levees = levee_strips(context, th.levees, shapes, big)
    seeds = island_seeds(context, th.islands)                                      # rule 4
    removable = big | levees
    keep = np.ones(triangles.shape[0], dtype=bool)
    _remove_from(context, removable & (context.on_hull | seeds | levees), keep, removable, levees, progress)  # 5
    second = levee_strips(context, th.levees, shapes, big & ~keep) & keep & ~levees  # rule 6
    second = touching(second, context.neighbours, ~keep)
    if second.any():
        levees = levees | second
        _remove_from(context, second, keep, removable, levees, progress)
    quiet = quiet_islands(context, th.islands, big & keep)                         # rule 7
    if quiet.any():
        _remove_from(context, quiet, keep, removable, levees, progress)
    keep |= stranded_strips(context, th.levees, levees & ~keep, keep) & ~big       # rule 8
    progress.report(0.7)
    refill_specks(context, keep)                                                   # rule 9
    carved = keep.copy()
    keep, isolated = repair(context, th.repair, keep, levees, seeds | levees | quiet, progress)
    progress.report(1.0)
    return Carving(keep=keep, isolated=isolated, spacing=context.spacing, carved=carved, repaired=keep & ~carved)


def _remove_from(context: CarveContext, front: np.ndarray, keep: np.ndarray, removable: np.ndarray,
                 levees: np.ndarray, progress: Progress) -> None:
    """Clear ``keep`` from the ``front`` triangles on, spreading to neighbours that are
    ``removable``, and along a levee strip (``levees``) but not out of it into the triangles
    beside it: those are judged from the outside, as everywhere (a strip across a floodplain has
    big water triangles on both sides)."""
    neighbours = context.neighbours
    while front.any():
        keep[front] = False
        from_water = reached(neighbours, front & ~levees)
        from_levee = reached(neighbours, front & levees)
        front = keep & ((from_water & removable) | (from_levee & levees))
        progress.check()
