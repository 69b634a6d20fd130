"""The parameters of the water the user has: a shoreline (WATER, LAND), the model area (EXTENT,
REACH), a DEM for the depths the soundings do not give (DEPTH_RASTER) and BREAKLINES."""

from __future__ import annotations

from qgis.core import (
    QgsProcessingParameterBoolean,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterNumber,
    QgsProcessingParameterRasterLayer,
)

from ..core.remesh.bed import FAR_ELEMENTS
from ..core.shoreline import REACH_ELEMENTS
from . import compat

DEPTH_RASTER_OPTIONS = (
    (True, "Depth, positive down"),
    (False, "Elevation, positive up (DEMs such as CUDEM and GEBCO)"),
)

SHORELINE_HELP = """
<li><b>Water</b> (WATER, optional polygons) and <b>land</b> (LAND, optional polygons): a shoreline
you already have (a national shoreline, a chart's land and depth areas, OpenStreetMap land or
water polygons). Points on land are dropped (reason: on land; a warning when they are more than 1%
of them). With NODES=0 the elements whose centroid is on land are removed, and so is any element
more than 1% on land (a triangle from sounding to sounding across a spit or a bank; its nodes left
in no element are dropped: its elements crossed land). With NODES=1 the mesh fills the shoreline's
water inside the model area, its edge on the shore and its islands the shoreline's. Layers in
another CRS are transformed; invalid polygons are refused (run 'Fix geometries').</li>
"""

MODEL_AREA_HELP = f"""
<li><b>Model area</b> (EXTENT, optional polygons): the area to mesh; nothing is meshed outside it
(soundings outside are dropped: outside the model area); its edges that are not shore are the
open-sea edge. Without it, the model area is the soundings' outline with its gaps filled and,
with a shoreline, reaching REACH towards the shore. <b>Reach</b> (REACH, m, advanced): how far
(0 = {REACH_ELEMENTS:g} element sizes; the gaps between the soundings and the shore up to twice
that are meshed, and gaps between survey lines up to twice that are filled).</li>
"""

DEPTH_RASTER_HELP = f"""
<li><b>Depth raster</b> (DEPTH_RASTER, optional, NODES=1): a DEM (CUDEM, GEBCO, a lidar survey) for
the depths where the soundings do not reach; DEPTH_RASTER_CONVENTION 0 = depths, 1 = elevations
(default). Without WATER or LAND, its land (where its bed is at or above 0 m, bounded by the
0 m contour of the surface bilinear between its cell centres, as <i>Generate mesh from bathymetry
raster</i> draws it; its cells without data are not land) is the LAND, and the log says so
(DEPTH_RASTER_LAND, advanced, false: the depths only). Where neither reaches, a node at the shore
takes the shore level (depth 0) and one between the soundings and the shore the linear
interpolation between them. OUTPUT_NODES gives
each node's depth_source and data_distance; the log warns about nodes more than
{FAR_ELEMENTS:g} elements from any data.</li>
"""

BREAKLINES_HELP = """
<li><b>Breaklines</b> (BREAKLINES, optional lines, Z optional): lines the element edges follow
(channel edges, levee and jetty crests). With NODES=0 they are constrained edges between the
soundings and the line's vertices (needs PythonCDT: <code>python3 -m pip install pythoncdt</code>);
with NODES=1 they are embedded in the quality mesh. A vertex takes its z from the line where the
line has Z (in the DEPTH_CONVENTION of the points), else from the soundings.</li>
"""


class ShorelineParameterNames:
    """The names of the shoreline, model-area, depth-raster and breakline parameters."""

    WATER = "WATER"
    LAND = "LAND"
    EXTENT = "EXTENT"
    REACH = "REACH"
    DEPTH_RASTER = "DEPTH_RASTER"
    DEPTH_RASTER_CONVENTION = "DEPTH_RASTER_CONVENTION"
    DEPTH_RASTER_LAND = "DEPTH_RASTER_LAND"
    BREAKLINES = "BREAKLINES"


def add_shoreline_parameters(alg, breaklines: bool = True, model_area: bool = False, depth_raster: bool = False) -> None:
    """Optional WATER and LAND polygon layers, (where asked) the model area (EXTENT, REACH), a
    DEPTH_RASTER, and a BREAKLINES line layer."""
    alg.addParameter(QgsProcessingParameterFeatureSource(
        alg.WATER, alg.tr("Water polygons (the mesh stays inside them)"), [compat.SOURCE_POLYGON], optional=True))
    alg.addParameter(QgsProcessingParameterFeatureSource(
        alg.LAND, alg.tr("Land polygons (the mesh stays outside them)"), [compat.SOURCE_POLYGON], optional=True))
    advanced = []
    if model_area:
        alg.addParameter(QgsProcessingParameterFeatureSource(
            alg.EXTENT, alg.tr("Model area (the mesh stays inside it)"), [compat.SOURCE_POLYGON], optional=True))
        advanced.append(QgsProcessingParameterNumber(
            alg.REACH, alg.tr(f"Reach of the model area towards the shore (m; 0: {REACH_ELEMENTS:g} element sizes)"),
            type=compat.NUMBER_DOUBLE, defaultValue=0.0, minValue=0.0))
    if depth_raster:
        alg.addParameter(QgsProcessingParameterRasterLayer(
            alg.DEPTH_RASTER, alg.tr("Depth raster for where the soundings do not reach (NODES=1)"), optional=True))
        advanced.append(QgsProcessingParameterEnum(
            alg.DEPTH_RASTER_CONVENTION, alg.tr("Values of the depth raster"),
            [label for _, label in DEPTH_RASTER_OPTIONS], defaultValue=1))
        advanced.append(QgsProcessingParameterBoolean(
            alg.DEPTH_RASTER_LAND, alg.tr("Without WATER or LAND, the depth raster's land (above 0 m) is the LAND"),
            defaultValue=True))
    for parameter in advanced:
        parameter.setFlags(parameter.flags() | compat.PARAMETER_ADVANCED)
        alg.addParameter(parameter)
    if breaklines:
        alg.addParameter(QgsProcessingParameterFeatureSource(
            alg.BREAKLINES, alg.tr("Breaklines (element edges follow them)"), [compat.SOURCE_LINE], optional=True))


def reach_choice(alg, parameters, context) -> float:
    """REACH in metres (0: the default, some element sizes), 0 where ``alg`` has none."""
    return alg.parameterAsDouble(parameters, alg.REACH, context) if parameters.get(alg.REACH) is not None else 0.0
