"""The adaptive boundary (the default): the water carved out of the Delaunay triangulation by the
local node spacing. :func:`carve` runs the rules, one module each, in the order its module's
docstring gives; every number is a field of :class:`AdaptiveThresholds`."""

from .carve import DEFAULT_THRESHOLDS, TIGHTNESS_RANGE, AdaptiveThresholds, Carving, carve
from .context import CarveContext, carve_context

__all__ = ["DEFAULT_THRESHOLDS", "TIGHTNESS_RANGE", "AdaptiveThresholds", "CarveContext", "Carving", "carve",
           "carve_context"]
