"""The parameters several algorithms share: their definitions, option lists and readers.

Each ``add_*`` function adds parameters to an algorithm (names are the algorithm's class
constants); each ``*_choice`` reads them back. No algorithm imports another algorithm.
"""

from __future__ import annotations

from qgis.core import (
    QgsProcessingParameterCrs,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterField,
    QgsProcessingParameterNumber,
)

from ..core import remesh
from ..core.boundary.adaptive import TIGHTNESS_RANGE
from ..core.open_boundaries import KINDS, SNAP_EDGES, kinds_help
from ..core.remesh.domain import MIN_PART_ELEMENTS, OPENING_RADIUS
from . import compat

# (core value, label) pairs; the index is the enum value scripts and models use: append, never renumber.
BOUNDARY_METHOD_OPTIONS = (
    ("chetn", "CHETN-VI-47 boundary tracing (the paper)"),
    ("adaptive", "Adaptive: islands, separate water bodies, local spacing (default)"),
)
DEFAULT_BOUNDARY_METHOD = 1
FILTER_OPTIONS = (
    ("boundary-nodes", "Delete elements with three boundary nodes (CHETN-VI-47)"),
    ("centroid", "Keep elements whose centroid is inside the boundary (the paper's proposed fix)"),
)
DEFAULT_FILTER = 1
DEPTH_OPTIONS = (
    (True, "Depth, positive down (soundings)"),
    (False, "Elevation, positive up (bed level)"),
)
MESH_FILE_FILTER = (
    "AdH / SMS 2D mesh, AdH 4.31 and later (*.2dm);;"
    "Same mesh named .3dm, for older AdH 4.x and SMS projects (*.3dm)"
)


class ScatterParameterNames:
    """The names of the depth-node parameters (:func:`add_scatter_parameters`)."""

    INPUT = "INPUT"
    Z_FIELD = "Z_FIELD"
    TARGET_CRS = "TARGET_CRS"


class BoundaryParameterNames:
    """BOUNDARY_METHOD and TIGHTNESS (:func:`add_boundary_parameters`)."""

    BOUNDARY_METHOD = "BOUNDARY_METHOD"
    TIGHTNESS = "TIGHTNESS"


class FilterParameterNames:
    """FILTER and MATERIAL (:func:`add_filter_parameters`)."""

    FILTER = "FILTER"
    MATERIAL = "MATERIAL"


class AdhParameterNames:
    """DEPTH_CONVENTION, WATER_SURFACE (:func:`add_adh_parameters`) and NUMBERING
    (:func:`add_numbering_parameter`)."""

    DEPTH_CONVENTION = "DEPTH_CONVENTION"
    WATER_SURFACE = "WATER_SURFACE"
    NUMBERING = "NUMBERING"


class OpenBoundaryParameterNames:
    """The open boundaries and the run (:func:`add_open_boundary_parameters`)."""

    OPEN_BOUNDARIES = "OPEN_BOUNDARIES"
    SNAP_TOLERANCE = "SNAP_TOLERANCE"
    DURATION = "DURATION"
    TIME_STEP = "TIME_STEP"


def add_scatter_parameters(alg) -> None:
    """INPUT, Z_FIELD and TARGET_CRS: the same three for every algorithm reading depth nodes."""
    alg.addParameter(QgsProcessingParameterFeatureSource(
        alg.INPUT, alg.tr("Input point layer (depth nodes)"), [compat.SOURCE_POINT]))
    alg.addParameter(QgsProcessingParameterField(
        alg.Z_FIELD, alg.tr("Depth field (empty: the points' Z value)"), parentLayerParameterName=alg.INPUT,
        type=compat.FIELD_NUMERIC, optional=True))
    alg.addParameter(QgsProcessingParameterCrs(
        alg.TARGET_CRS, alg.tr("Target CRS, projected in metres (empty: input CRS or UTM zone)"), optional=True))


def add_boundary_parameters(alg) -> None:
    """BOUNDARY_METHOD and TIGHTNESS."""
    alg.addParameter(QgsProcessingParameterEnum(
        alg.BOUNDARY_METHOD, alg.tr("Boundary method"), [label for _, label in BOUNDARY_METHOD_OPTIONS],
        defaultValue=DEFAULT_BOUNDARY_METHOD))
    tightness = QgsProcessingParameterNumber(
        alg.TIGHTNESS, alg.tr("Boundary tightness (adaptive method; below 1 tighter, above 1 looser)"),
        type=compat.NUMBER_DOUBLE, defaultValue=1.0, minValue=TIGHTNESS_RANGE[0], maxValue=TIGHTNESS_RANGE[1])
    tightness.setFlags(tightness.flags() | compat.PARAMETER_ADVANCED)
    alg.addParameter(tightness)


def boundary_choice(alg, parameters, context):
    """``(method name, tightness)`` from BOUNDARY_METHOD and TIGHTNESS."""
    method = BOUNDARY_METHOD_OPTIONS[alg.parameterAsEnum(parameters, alg.BOUNDARY_METHOD, context)][0]
    return method, alg.parameterAsDouble(parameters, alg.TIGHTNESS, context)


def add_filter_parameters(alg) -> None:
    """FILTER and MATERIAL."""
    alg.addParameter(QgsProcessingParameterEnum(
        alg.FILTER, alg.tr("Element filter"), [label for _, label in FILTER_OPTIONS], defaultValue=DEFAULT_FILTER))
    alg.addParameter(QgsProcessingParameterNumber(
        alg.MATERIAL, alg.tr("Material number of the elements"), type=compat.NUMBER_INTEGER,
        defaultValue=1, minValue=1))


def filter_choice(alg, parameters, context):
    """``(filter name, material)`` from FILTER and MATERIAL."""
    rule = FILTER_OPTIONS[alg.parameterAsEnum(parameters, alg.FILTER, context)][0]
    return rule, alg.parameterAsInt(parameters, alg.MATERIAL, context)


def add_adh_parameters(alg, advanced: bool = True, convention: int = 0) -> None:
    """DEPTH_CONVENTION (default ``convention``) and WATER_SURFACE for the AdH files."""
    depth = QgsProcessingParameterEnum(
        alg.DEPTH_CONVENTION, alg.tr("Depth convention of z"), [label for _, label in DEPTH_OPTIONS],
        defaultValue=convention)
    surface = QgsProcessingParameterNumber(
        alg.WATER_SURFACE, alg.tr("Initial water surface elevation for the hotstart"),
        type=compat.NUMBER_DOUBLE, defaultValue=0.0)
    for parameter in (depth, surface):
        if advanced:
            parameter.setFlags(parameter.flags() | compat.PARAMETER_ADVANCED)
        alg.addParameter(parameter)


def adh_choice(alg, parameters, context):
    """``(z is a depth, water surface)`` from DEPTH_CONVENTION and WATER_SURFACE."""
    z_is_depth = DEPTH_OPTIONS[alg.parameterAsEnum(parameters, alg.DEPTH_CONVENTION, context)][0]
    return z_is_depth, alg.parameterAsDouble(parameters, alg.WATER_SURFACE, context)


NUMBERING_OPTIONS = (
    ("bandwidth", "Small bandwidth for AdH's solver (reverse Cuthill-McKee; default)"),
    ("input", "Input order of the points"),
)


def add_numbering_parameter(alg) -> None:
    """NUMBERING: how the mesh nodes are numbered (the AdH ids and n1, n2, n3)."""
    numbering = QgsProcessingParameterEnum(
        alg.NUMBERING, alg.tr("Node numbering"), [label for _, label in NUMBERING_OPTIONS], defaultValue=0)
    numbering.setFlags(numbering.flags() | compat.PARAMETER_ADVANCED)
    alg.addParameter(numbering)


def numbering_choice(alg, parameters, context) -> str:
    return NUMBERING_OPTIONS[alg.parameterAsEnum(parameters, alg.NUMBERING, context)][0]


def _open_boundaries_help() -> str:
    kinds = "".join(f"<li><code>{line.split(':', 1)[0]}</code>:{line.split(':', 1)[1]}</li>"
                    for line in kinds_help().splitlines())
    return ("<li><b>Open boundaries</b> (OPEN_BOUNDARIES, optional): lines drawn along the mesh edge, each "
            f"snapped to the run of boundary nodes it covers, with a text field <code>kind</code> ("
            f"{', '.join(KINDS)}):<ul>{kinds}</ul>Every edge no line opens is a closed wall.</li>")


OPEN_BOUNDARIES_HELP = _open_boundaries_help()


def add_open_boundary_parameters(alg) -> None:
    """OPEN_BOUNDARIES (optional lines along the mesh edge), SNAP_TOLERANCE, DURATION, TIME_STEP."""
    alg.addParameter(QgsProcessingParameterFeatureSource(
        alg.OPEN_BOUNDARIES, alg.tr("Open boundaries for AdH (lines along the mesh edge, field 'kind')"),
        [compat.SOURCE_LINE], optional=True))
    snap = QgsProcessingParameterNumber(
        alg.SNAP_TOLERANCE, alg.tr(f"Snap tolerance of the open boundary lines (m; 0: {SNAP_EDGES} boundary edges)"),
        type=compat.NUMBER_DOUBLE, defaultValue=0.0, minValue=0.0)
    duration = QgsProcessingParameterNumber(
        alg.DURATION, alg.tr("Duration of the AdH run (hours)"), type=compat.NUMBER_DOUBLE, defaultValue=1.0,
        minValue=0.001)
    step = QgsProcessingParameterNumber(
        alg.TIME_STEP, alg.tr("Time step of the AdH run (seconds)"), type=compat.NUMBER_DOUBLE, defaultValue=10.0,
        minValue=0.001)
    for parameter in (snap, duration, step):
        parameter.setFlags(parameter.flags() | compat.PARAMETER_ADVANCED)
        alg.addParameter(parameter)


def run_choice(alg, parameters, context):
    """``(duration in s, time step in s, snap tolerance in m)``."""
    return (3600.0 * alg.parameterAsDouble(parameters, alg.DURATION, context),
            alg.parameterAsDouble(parameters, alg.TIME_STEP, context),
            alg.parameterAsDouble(parameters, alg.SNAP_TOLERANCE, context))


NODES_OPTIONS = (
    ("soundings", "The soundings are the nodes (CHETN-VI-47; default)"),
    ("quality", "A quality mesh of the water at the element size asked for, depths from the soundings "
                "(needs Gmsh or PythonCDT)"),
)
MESHER_OPTIONS = (
    ("auto", "Automatic: the lattice engine where the size is one size (MIN_SIZE = MAX_SIZE), Gmsh elsewhere"),
    ("gmsh", "Gmsh (Frontal-Delaunay): three elements across the most channel points"),
    ("lattice", "Lattice engine (PythonCDT): the fastest, no Gmsh needed"),
)
SIZE_MODE_OPTIONS = (
    ("constant", "Constant: ELEMENT_SIZE everywhere"),
    ("data", "Following the data: the local spacing of the soundings"),
    ("depth", "Growing with depth: ELEMENT_SIZE at the median depth, times the square root of depth over it"),
)
DEPTH_METHOD_OPTIONS = (
    ("auto", "Automatic: linear on the soundings' TIN, the mean of the soundings where elements are coarser"),
    ("linear", "Linear on the soundings' TIN"),
    ("mean", "Mean of the soundings within half an element"),
)


QUALITY_DEFAULTS = remesh.QualityOptions()
QUALITY_HELP = """
<li><b>Mesh nodes</b> (NODES): 0 = the soundings are the nodes (CHETN-VI-47, default); 1 = a quality
mesh of the water domain at the element size asked for, each node's depth from the soundings
(linear on their TIN where the mesh is finer than the data, the mean of the soundings round the
node where it is coarser). Needs Gmsh (<code>python3 -m pip install gmsh</code>) or PythonCDT
(<code>python3 -m pip install pythoncdt</code>; see MESHER). Soundings in the water feed the depths
and are not dropped; the log says how many did.</li>
<li><b>Element size</b> (ELEMENT_SIZE, m): 0 = the size at which a uniform mesh of the water would have as many
nodes as there are soundings (their mean density); the refinement at the shore and in channels, the
grading and SIZE_MODE add nodes to that, and the log gives the count.</li>
"""
QUALITY_ADVANCED_HELP = f"""
<li>Advanced, NODES=1 only: SIZE_MODE 0 = constant, 1 = the local spacing of the data, 2 = growing
with the square root of depth; MIN_SIZE and MAX_SIZE (m; 0 = {remesh.MIN_SIZE_FRACTION:g} and
{remesh.MAX_SIZE_FACTOR:g} times the element size, or the data's 1st and 99th percentile spacing);
SHORE_SIZE (m; 0 = none); GRADING ({QUALITY_DEFAULTS.grading:g}: neighbouring elements differ by at most
about {100 * QUALITY_DEFAULTS.grading:.0f}%); CHANNEL_ELEMENTS ({QUALITY_DEFAULTS.channel_elements}: at
least that many elements across every channel wider than that many minimum sizes; 0 = off);
DEPTH_METHOD 0 = automatic, 1 = linear, 2 = mean; MESHER 0 = automatic (the lattice engine where the
size is one size, MIN_SIZE = MAX_SIZE: as well shaped and several times faster; Gmsh elsewhere, the
lattice engine where Gmsh is not installed), 1 = Gmsh, 2 = the lattice engine (PythonCDT; graded
water about twice as fast as Gmsh and as evenly graded, slightly fewer channel points three elements
across). Water narrower than {2 * OPENING_RADIUS:g} MIN_SIZE
and islands or water bodies smaller than {MIN_PART_ELEMENTS:g} elements are left out and reported in
the log.</li>
"""
QUALITY_HELP += QUALITY_ADVANCED_HELP


class QualityParameterNames:
    """The names of the quality-mesh parameters, for the algorithms that have them."""

    NODES = "NODES"
    ELEMENT_SIZE = "ELEMENT_SIZE"
    SIZE_MODE = "SIZE_MODE"
    MIN_SIZE = "MIN_SIZE"
    MAX_SIZE = "MAX_SIZE"
    SHORE_SIZE = "SHORE_SIZE"
    GRADING = "GRADING"
    CHANNEL_ELEMENTS = "CHANNEL_ELEMENTS"
    DEPTH_METHOD = "DEPTH_METHOD"
    MESHER = "MESHER"


def add_quality_parameters(alg) -> None:
    """NODES, ELEMENT_SIZE and (advanced) SIZE_MODE, MIN_SIZE, MAX_SIZE, SHORE_SIZE, GRADING,
    CHANNEL_ELEMENTS, DEPTH_METHOD, MESHER: the model-ready mesh (core.remesh.QualityOptions)."""
    alg.addParameter(QgsProcessingParameterEnum(
        alg.NODES, alg.tr("Mesh nodes"), [label for _, label in NODES_OPTIONS], defaultValue=0))
    alg.addParameter(QgsProcessingParameterNumber(
        alg.ELEMENT_SIZE, alg.tr("Element size of the quality mesh (m; 0: the soundings' mean density)"),
        type=compat.NUMBER_DOUBLE, defaultValue=0.0, minValue=0.0))
    advanced = [
        QgsProcessingParameterEnum(alg.SIZE_MODE, alg.tr("Element size of the quality mesh follows"),
                                   [label for _, label in SIZE_MODE_OPTIONS], defaultValue=0),
        QgsProcessingParameterNumber(alg.MIN_SIZE, alg.tr("Minimum element size (m; 0: chosen from the data)"),
                                     type=compat.NUMBER_DOUBLE, defaultValue=0.0, minValue=0.0),
        QgsProcessingParameterNumber(alg.MAX_SIZE, alg.tr("Maximum element size (m; 0: chosen from the data)"),
                                     type=compat.NUMBER_DOUBLE, defaultValue=0.0, minValue=0.0),
        QgsProcessingParameterNumber(alg.SHORE_SIZE, alg.tr("Element size at the shore (m; 0: no shore refinement)"),
                                     type=compat.NUMBER_DOUBLE, defaultValue=0.0, minValue=0.0),
        QgsProcessingParameterNumber(alg.GRADING, alg.tr("Grading: how much neighbouring elements may differ in size"),
                                     type=compat.NUMBER_DOUBLE, defaultValue=QUALITY_DEFAULTS.grading,
                                     minValue=remesh.GRADING_RANGE[0], maxValue=remesh.GRADING_RANGE[1]),
        QgsProcessingParameterNumber(alg.CHANNEL_ELEMENTS, alg.tr("Elements across channels (0: off)"),
                                     type=compat.NUMBER_INTEGER, defaultValue=QUALITY_DEFAULTS.channel_elements,
                                     minValue=remesh.CHANNEL_ELEMENTS_RANGE[0], maxValue=remesh.CHANNEL_ELEMENTS_RANGE[1]),
        QgsProcessingParameterEnum(alg.DEPTH_METHOD, alg.tr("Depths of the quality mesh's nodes"),
                                   [label for _, label in DEPTH_METHOD_OPTIONS], defaultValue=0),
        QgsProcessingParameterEnum(alg.MESHER, alg.tr("Mesher of the quality mesh"),
                                   [label for _, label in MESHER_OPTIONS], defaultValue=0),
    ]
    for parameter in advanced:
        parameter.setFlags(parameter.flags() | compat.PARAMETER_ADVANCED)
        alg.addParameter(parameter)


def quality_choice(alg, parameters, context):
    """The ``QualityOptions`` of a NODES=1 run, or None for the soundings-as-nodes mesh."""
    from ..core.remesh import QualityOptions

    if NODES_OPTIONS[alg.parameterAsEnum(parameters, alg.NODES, context)][0] != "quality":
        return None
    return QualityOptions(
        element_size=alg.parameterAsDouble(parameters, alg.ELEMENT_SIZE, context),
        size_mode=SIZE_MODE_OPTIONS[alg.parameterAsEnum(parameters, alg.SIZE_MODE, context)][0],
        min_size=alg.parameterAsDouble(parameters, alg.MIN_SIZE, context),
        max_size=alg.parameterAsDouble(parameters, alg.MAX_SIZE, context),
        shore_size=alg.parameterAsDouble(parameters, alg.SHORE_SIZE, context),
        grading=alg.parameterAsDouble(parameters, alg.GRADING, context),
        channel_elements=alg.parameterAsInt(parameters, alg.CHANNEL_ELEMENTS, context),
        depth_method=DEPTH_METHOD_OPTIONS[alg.parameterAsEnum(parameters, alg.DEPTH_METHOD, context)][0],
        engine=MESHER_OPTIONS[alg.parameterAsEnum(parameters, alg.MESHER, context)][0])


def check_quality_parameters(alg, parameters, context):
    """``(ok, message)`` for checkParameterValues: a NODES=1 run needs its mesher (Gmsh or
    PythonCDT), and options in range."""
    options = quality_choice(alg, parameters, context)
    if options is None:
        return True, ""
    from ..core.remesh import require_mesher

    try:
        options.check()
        require_mesher(options.engine)
    except ValueError as error:
        return False, str(error)
    return True, ""


def check_mesh_parameters(alg, parameters, context):
    """``(ok, message)`` of the algorithms that mesh soundings: the quality options, then the
    engine that breaklines need."""
    for check in (check_quality_parameters, check_breaklines_engine):
        ok, message = check(alg, parameters, context)
        if not ok:
            return ok, message
    return True, ""


def check_breaklines_engine(alg, parameters, context):
    """``(ok, message)``: breaklines with NODES=0 need PythonCDT."""
    if not parameters.get(alg.BREAKLINES) or quality_choice(alg, parameters, context) is not None:
        return True, ""
    from ..core.engine import BREAKLINES_NEED_PYTHONCDT, pythoncdt_version

    return (True, "") if pythoncdt_version() else (False, BREAKLINES_NEED_PYTHONCDT)
