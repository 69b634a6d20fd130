"""Model-ready meshes: a quality mesh of the water domain at the element size the modeller asks
for, with every node's depth from the soundings.

The nodes-as-soundings mesh of the pipeline (its boundary and its TIN) comes first; then
:func:`quality_mesh` sizes the domain (:mod:`.sizing`), resamples its rings at that size
(:mod:`.domain`), meshes it with Gmsh (:mod:`.gmsh_mesher`) and takes the depths from the
soundings (:mod:`.depths`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np
import shapely

from ..memory import reusing_freed_memory
from ..mesh import MADE, NO_ROW, Mesh, element_materials, quality_summary, triangle_quality
from ..progress import Progress, as_progress
from ..shoreline import REACH_ELEMENTS, Shoreline, model_water
from ..spacing import data_spacing
from ..tasks import Runner
from ..topology import boundary_rings, orient_counter_clockwise
from .bed import Bed, bed_arrays, readmitted_soundings, soundings_bed
from .depths import DEPTH_METHODS
from .domain import embedded_lines, islands_meshed_over, open_domain, small_water_left_out
from .gmsh_mesher import INSTALL_HINT, gmsh_version, mesh_domain, require_gmsh
from .rings import resample_domain
from .sizing import SIZE_MODES, size_field
from .smoothing import odt_smoothed

MIN_SIZE_FRACTION = 0.2  # MIN_SIZE 0: a fifth of the element size
MAX_SIZE_FACTOR = 10.0  # MAX_SIZE 0: ten times the element size
NODE_AREA = 0.5 * math.sqrt(3.0)  # water per node of a mesh of equilateral triangles of edge 1
GRADING_RANGE = (0.05, 2.0)
# The quality mesh's mesher: Gmsh's Frontal-Delaunay, lattices on PythonCDT, or "auto": the
# lattice where the size is one size (as well shaped, several times faster), Gmsh elsewhere
# (three elements across a few more channel points), the lattice where Gmsh cannot run.
ENGINES = ("auto", "gmsh", "lattice")
CHANNEL_ELEMENTS_RANGE = (0, 20)

__all__ = ["DEPTH_METHODS", "ENGINES", "INSTALL_HINT", "SIZE_MODES", "Bed", "QualityOptions", "bed_mesh", "chosen_sizes",
           "data_spacing", "gmsh_version", "quality_mesh", "require_mesher", "soundings_bed"]


def require_mesher(engine: str) -> None:
    """A ``ValueError`` saying what to install when ``engine`` cannot run here (for "auto":
    neither Gmsh nor PythonCDT)."""
    from ..engine import INSTALL_HINT as PYTHONCDT_HINT
    from ..engine import pythoncdt_version

    if engine == "gmsh":
        require_gmsh()
    elif engine == "lattice" and not pythoncdt_version():
        raise ValueError(f"the lattice engine of the quality mesh needs PythonCDT, which is not installed: "
                         f"{PYTHONCDT_HINT} (into QGIS's Python), or choose MESHER Gmsh")
    elif engine == "auto" and not pythoncdt_version() and gmsh_version()[0] is None:
        raise ValueError(f"the quality mesh (NODES=1) needs Gmsh or PythonCDT, and neither is available "
                         f"({gmsh_version()[1]}); {INSTALL_HINT}")


def chosen_engine(engine: str, one_size: bool) -> Tuple[str, str]:
    """``(engine, note)``: the mesher that runs for ``engine`` when the size function is
    ``one_size`` or not, and a log note where "auto" had to do without Gmsh."""
    from ..engine import pythoncdt_version

    if engine != "auto":
        return engine, ""
    if one_size and pythoncdt_version():
        return "lattice", ""
    if gmsh_version()[0] is not None or not pythoncdt_version():
        return "gmsh", ""
    return "lattice", (f"Gmsh is not available ({gmsh_version()[1]}): the lattice engine meshed the water; where the size "
                       f"varies it puts three elements across slightly fewer channel points than Gmsh does; {INSTALL_HINT}")


@dataclass(frozen=True)
class QualityOptions:
    """How the quality mesh is sized and how its depths are found. Sizes in metres; 0 means
    "chosen from the data": ``element_size`` the size at which a uniform mesh of the water has as many nodes as
    there are soundings (the data's mean density, whatever the survey pattern), ``min_size``
    a fifth and ``max_size`` ten times it (size mode "data": the 1st and 99th percentiles of the
    soundings' spacing, the minimum at least a fifth of the element size)."""

    element_size: float = 0.0
    size_mode: str = "constant"
    min_size: float = 0.0
    max_size: float = 0.0
    shore_size: float = 0.0
    grading: float = 0.25
    channel_elements: int = 3
    depth_method: str = "auto"
    engine: str = "auto"

    def check(self) -> None:
        """Raise ``ValueError`` naming the parameter that is out of range."""
        if self.engine not in ENGINES:
            raise ValueError(f"unknown mesh engine {self.engine!r}; choose one of {', '.join(ENGINES)}")
        if self.size_mode not in SIZE_MODES:
            raise ValueError(f"unknown size mode {self.size_mode!r}; choose one of {', '.join(SIZE_MODES)}")
        if self.depth_method not in DEPTH_METHODS:
            raise ValueError(f"unknown depth method {self.depth_method!r}; choose one of {', '.join(DEPTH_METHODS)}")
        for name, value in (("ELEMENT_SIZE", self.element_size), ("MIN_SIZE", self.min_size),
                            ("MAX_SIZE", self.max_size), ("SHORE_SIZE", self.shore_size)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be zero (chosen from the data) or a positive size in metres, "
                                 f"not {value!r}")
        if self.min_size and self.max_size and self.min_size > self.max_size:
            raise ValueError(f"MIN_SIZE ({self.min_size:g} m) is larger than MAX_SIZE ({self.max_size:g} m); "
                             "swap them or leave one at 0")
        low, high = GRADING_RANGE
        if not (low <= self.grading <= high):
            default = QualityOptions.grading
            raise ValueError(f"GRADING must be between {low:g} and {high:g} ({default:g}: neighbouring elements differ "
                             f"by at most about {100 * default:.0f}%), not {self.grading!r}")
        low, high = CHANNEL_ELEMENTS_RANGE
        if not (low <= self.channel_elements <= high) or int(self.channel_elements) != self.channel_elements:
            raise ValueError(f"CHANNEL_ELEMENTS must be a whole number from {low} (off) to {high}, not "
                             f"{self.channel_elements!r}")


def _two_digits(value: float) -> float:
    """``value`` rounded to two significant digits (a size a modeller would write down)."""
    if value <= 0 or not math.isfinite(value):
        return value
    scale = 10.0 ** (math.floor(math.log10(value)) - 1)
    return round(value / scale) * scale


def chosen_sizes(spacing: np.ndarray, area: float, options: QualityOptions,
                 count: Optional[int] = None) -> Tuple[float, float, float]:
    """``(element_size, min_size, max_size)`` in metres: ``options``' own, or where 0, chosen
    from the soundings' local ``spacing (n,)`` and the water's ``area`` (m2; see
    :class:`QualityOptions`); ``count``: the number of data points (default ``n``)."""
    count = spacing.size if count is None else count
    base = options.element_size or default_element_size(area, count)
    if options.size_mode == "data":  # the data's own range of spacings
        low, high = np.percentile(spacing, [1.0, 99.0])  # never below a fifth of the element size:
        low = max(low, MIN_SIZE_FRACTION * base)  # clusters of soundings are not features of the water
        min_size, max_size = options.min_size or _two_digits(low), options.max_size or _two_digits(high)
    else:
        min_size = options.min_size or _two_digits(MIN_SIZE_FRACTION * base)
        max_size = options.max_size or _two_digits(MAX_SIZE_FACTOR * base)
    if options.size_mode == "constant":
        min_size = min(min_size, base)
        max_size = max(max_size, base)
    return base, min_size, max_size


@reusing_freed_memory
def quality_mesh(soundings: Mesh, domain=None, options: Optional[QualityOptions] = None, *,
                 material=1, numbering: str = "bandwidth", progress: Optional[Progress] = None,
                 breaklines: Optional[Sequence[np.ndarray]] = None, shoreline: Optional[Shoreline] = None,
                 reach: float = 0.0, raster: Optional[Callable[[np.ndarray], np.ndarray]] = None,
                 shore_depth: float = 0.0, cluster=None) -> Mesh:
    """A quality mesh of ``domain`` (shapely (Multi)Polygon; default: the soundings mesh's
    boundary) sized by ``options``, its depths from ``soundings`` (the nodes-as-soundings
    :class:`Mesh`, whose TIN interpolates them). ``breaklines``: ``(k, 3)`` lines (z in the
    soundings' convention, NaN where none) that element edges follow.

    ``shoreline`` (WATER, LAND, an EXTENT): the water of the shoreline inside the model area
    (:func:`..shoreline.model_water`, reaching ``reach`` metres, or REACH_ELEMENTS element sizes,
    from the soundings to the shore), its edge on the shore, where the nodes take ``shore_depth``
    (positive down) where no data reach. ``raster(points (q, 2)) -> depth (q,)`` (NaN where it has
    none): the depths where the soundings do not reach. Every sounding inside the water feeds the
    depths and is not dropped; the soundings mesh's other drops are carried over. ``cluster``:
    where Gmsh's strips run (a :class:`..tasks.Cluster`; None: here)."""
    options = options or QualityOptions()
    options.check()
    require_mesher(options.engine)
    progress = as_progress(progress)
    outline = shapely.force_2d(soundings.boundary if domain is None else domain)
    area = float(shapely.area(outline))  # the data's density is taken over their own outline
    if shoreline is not None and shoreline.given:
        base = options.element_size or default_element_size(area, soundings.nodes.shape[0])
        outline, water_notes = model_water(outline, shoreline, reach or REACH_ELEMENTS * base, progress.step(0.0, 0.04))
        for note in water_notes:
            progress.report(0.04, note)
    readmitted = readmitted_soundings(soundings, outline)
    bed = soundings_bed(*bed_arrays(soundings, readmitted, outline), options.depth_method, raster=raster,
                        shore_depth=shore_depth if shoreline is not None and shoreline.has_shore else None)
    with Runner(cluster) as runner:
        mesh = bed_mesh(bed, outline, options, crs=soundings.crs, z_is_depth=soundings.z_is_depth, material=material,
                        numbering=numbering, progress=progress, breaklines=breaklines, data_area=area,
                        shore=shoreline.shore(outline) if shoreline is not None and shoreline.has_shore else None,
                        runner=runner)
    left = np.setdiff1d(np.arange(soundings.dropped_rows.size), readmitted)
    if readmitted.size:
        progress.report(1.0, f"{readmitted.size:,} soundings the soundings mesh had dropped lie in the water meshed: "
                             "they fed the depths")
    return replace(mesh, dropped_rows=soundings.dropped_rows[left], dropped_xyz=soundings.dropped_xyz[left],
                   dropped_reasons=tuple(soundings.dropped_reasons[k] for k in left))


def default_element_size(area: float, count: int) -> float:
    """The element size at which a uniform mesh of ``area`` (m2) has ``count`` nodes, to two digits."""
    return _two_digits(math.sqrt(area / (NODE_AREA * max(count, 1))))


@reusing_freed_memory
def bed_mesh(bed: Bed, domain, options: QualityOptions, *, crs: Optional[str] = None, z_is_depth: bool = True,
             material=1, numbering: str = "bandwidth", progress: Optional[Progress] = None,
             breaklines: Optional[Sequence[np.ndarray]] = None, data_area: Optional[float] = None,
             shore=None, runner=None) -> Mesh:
    """The quality mesh of ``domain`` sized by ``options`` on ``bed`` (see :func:`quality_mesh`);
    ``data_area``: the area over which the data's density is taken (default: the domain's);
    ``shore``: the shoreline's lines, whose nodes take the shore depth where no data reach;
    ``runner``: the :class:`..tasks.Runner` whose workers mesh Gmsh's strips."""
    progress = as_progress(progress)
    options.check()
    require_mesher(options.engine)
    domain = shapely.force_2d(domain)
    area = float(shapely.area(domain)) if data_area is None else data_area
    base, min_size, max_size = chosen_sizes(bed.spacing, area, options, bed.count)
    notes: List[str] = []
    if not options.element_size:
        notes.append(f"element size {base:g} m: a uniform mesh of the water at this size would have as many nodes as "
                     f"there are data points ({bed.count:,}); the refinement at the shore and in channels, the "
                     "grading and the size mode add nodes to that")
    progress.report(0.05, f"quality mesh: {options.size_mode} size {base:g} m, between {min_size:g} and "
                          f"{max_size:g} m, grading {options.grading:g}")
    opened, opening_notes = open_domain(domain, min_size, progress.step(0.05, 0.07))
    notes.extend(opening_notes)
    def sized(water, stage: Progress, features: bool = True):
        return size_field(water, mode=options.size_mode, element_size=base, min_size=min_size, max_size=max_size,
                          grading=options.grading, channel_elements=int(options.channel_elements) if features else 0,
                          shore_size=options.shore_size if features else 0.0, soundings=bed.samples,
                          spacing=bed.spacing, progress=stage)

    # An island or a water body is judged by the size the water would have without the features
    # (a gap in the data is no channel to refine round itself): the size asked, of the data or of
    # the depth. What is meshed over or left out then shapes no size: the water meshed does.
    base_size = sized(opened, progress.step(0.07, 0.08), features=False)[0]
    filled, island_notes = islands_meshed_over(opened, base_size)
    kept, water_notes = small_water_left_out(filled, base_size)
    part_notes = water_notes + island_notes
    progress.report(0.08, "size function: shore, channel widths, narrow water, grading")
    size, field_note = sized(kept, progress.step(0.08, 0.12))
    notes.extend([field_note] if field_note else [])
    progress.report(0.12, f"size function on {size.points.shape[0]} background nodes")
    resampled, ring_notes = resample_domain(kept, size, progress.step(0.12, 0.15))
    notes.extend(part_notes + ring_notes)
    lines = []
    if breaklines:
        resampled, lines, line_note = embedded_lines(breaklines, resampled, size)
        notes.append(line_note)
    for note in notes:
        progress.report(0.15, note)
    engine, engine_note = chosen_engine(options.engine, size.one_size is not None)
    if engine_note:
        progress.report(0.15, engine_note)
    if engine == "lattice":
        from .lattice import lattice_mesh

        nodes_xy, triangles = lattice_mesh(resampled, size, lines=lines, progress=progress.step(0.15, 0.9))
    else:
        nodes_xy, triangles = mesh_domain(resampled, size, min_size=min_size, max_size=max_size,
                                          progress=progress.step(0.15, 0.9), lines=lines, runner=runner)
    triangles = orient_counter_clockwise(nodes_xy - nodes_xy.mean(axis=0), triangles)
    engine = f"Gmsh {gmsh_version()[0]}" if engine == "gmsh" else "lattice engine (PythonCDT)"
    progress.report(0.9, f"{engine}: {triangles.shape[0]} elements")
    rings = boundary_rings(nodes_xy, triangles)
    nodes_xy = odt_smoothed(nodes_xy, triangles, size.at(nodes_xy), _fixed_nodes(nodes_xy, rings, lines))
    progress.report(0.93, "nodes smoothed towards the size function")
    on_shore = np.zeros(nodes_xy.shape[0], dtype=bool)
    if shore is not None:
        ring_nodes = np.unique(np.concatenate(rings))
        on_shore[ring_nodes] = shapely.dwithin(shore, shapely.points(nodes_xy[ring_nodes]), 1e-3 * min_size)
    found = bed.depths(nodes_xy, size.at(nodes_xy), on_shore)
    z = found.depth if z_is_depth else -found.depth
    source = found.source.copy()
    if lines:
        z, on_line = _line_z(nodes_xy, z, lines)
        source[on_line] = MADE
    nodes = np.column_stack([nodes_xy, z])
    progress.report(0.97, found.note)
    if found.warning:
        progress.warn(found.warning)
    mesh = Mesh(nodes=nodes, triangles=triangles, materials=element_materials(triangles.shape[0], material),
                rings=tuple(rings), node_rows=np.full(nodes.shape[0], NO_ROW, dtype=np.int64), crs=crs,
                z_is_depth=z_is_depth, depth_source=source, data_distance=found.distance)
    mesh = mesh.numbered(numbering)
    progress.report(1.0, f"quality mesh: {mesh.nodes.shape[0]:,} nodes ({mesh.nodes.shape[0] / max(bed.count, 1):.2f} "
                         f"times the {bed.count:,} data points), {mesh.triangles.shape[0]:,} elements; quality: "
                         f"{quality_summary(triangle_quality(mesh.nodes, mesh.triangles))}")
    return mesh


def _line_vertices(lines: Sequence[np.ndarray], with_z: bool = False) -> np.ndarray:
    """``(k, 3)``: the vertices of ``lines`` (only those with a z, if ``with_z``)."""
    vertices = np.concatenate(lines) if lines else np.zeros((0, 3))
    return vertices[np.isfinite(vertices[:, 2])] if with_z else vertices


def _matched(nodes_xy: np.ndarray, vertices: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """``(on (N,) bool, vertex (N,))``: the nodes that are one of ``vertices (k, 3)``, and which."""
    from scipy.spatial import cKDTree

    if vertices.shape[0] == 0:
        return np.zeros(nodes_xy.shape[0], dtype=bool), np.zeros(nodes_xy.shape[0], dtype=np.int64)
    extent = float(np.ptp(nodes_xy, axis=0).max()) or 1.0
    distance, nearest = cKDTree(vertices[:, :2]).query(nodes_xy, k=1, distance_upper_bound=1e-9 * extent)
    return np.isfinite(distance), np.minimum(nearest, vertices.shape[0] - 1)


def _fixed_nodes(nodes_xy: np.ndarray, rings, lines: Sequence[np.ndarray]) -> np.ndarray:
    """``(N,) bool``: the nodes smoothing must not move: on a boundary ring or a breakline."""
    fixed, _ = _matched(nodes_xy, _line_vertices(lines))
    for ring in rings:
        fixed[ring] = True
    return fixed


def _line_z(nodes_xy: np.ndarray, z: np.ndarray, lines: Sequence[np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
    """``(z (N,), on_line (N,) bool)``: ``z`` with the nodes that are breakline vertices given the
    line's z, where it has one, and those nodes."""
    vertices = _line_vertices(lines, with_z=True)
    on_line, vertex = _matched(nodes_xy, vertices)
    z = z.copy()
    z[on_line] = vertices[vertex[on_line], 2]
    return z, on_line
