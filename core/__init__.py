"""AutoMesh core: the CHETN-VI-47 mesh generator in numpy, scipy, shapely and pyproj.

Nothing here imports QGIS. The public entry point is :func:`generate_mesh`; each step of the
paper is also a public function so that the Processing step algorithms can chain them. Every
producer returns a :class:`Mesh`, which every writer takes.
"""

from .boundary import BOUNDARY_METHODS, Boundary, detect_boundary
from .filtering import FILTERS, filter_elements
from .mesh import Mesh, element_materials, mesh_from_corners, quality_summary, triangle_quality
from .pipeline import find_boundary, generate_mesh, mesh_within_boundary
from .progress import Cancelled, Progress
from .raster import Grid, raster_mesh
from .scatter import DROP_REASONS, ScatterSet, read_scatter_set
from .shoreline import Shoreline
from .topology import boundary_rings
from .triangulate import Triangulation, triangulate

__all__ = [
    "BOUNDARY_METHODS",
    "Boundary",
    "Cancelled",
    "DROP_REASONS",
    "FILTERS",
    "Grid",
    "Mesh",
    "Progress",
    "ScatterSet",
    "Shoreline",
    "Triangulation",
    "boundary_rings",
    "detect_boundary",
    "element_materials",
    "filter_elements",
    "find_boundary",
    "generate_mesh",
    "mesh_from_corners",
    "mesh_within_boundary",
    "quality_summary",
    "raster_mesh",
    "read_scatter_set",
    "triangle_quality",
    "triangulate",
]
