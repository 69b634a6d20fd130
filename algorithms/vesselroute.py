"""automesh:vesselroute: the route of a vessel over a mesh, deep enough all the way."""

from __future__ import annotations

from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterMeshDatasetGroups,
    QgsProcessingParameterMeshLayer,
    QgsProcessingParameterNumber,
    QgsProcessingParameterPoint,
)

from ..core.route import vessel_route
from . import compat
from .adapter.crs import qgis_crs
from .adapter.readers import mesh_vertex_values, read_mesh_layer
from .adapter.writers import ROUTE_FIELDS, fields_of, write_route
from .base import AutoMeshAlgorithm
from .styles import style_on_load, style_route_layer


class VesselRoute(AutoMeshAlgorithm):
    MESH = "MESH"
    START = "START"
    END = "END"
    DRAFT = "DRAFT"
    UNDER_KEEL = "UNDER_KEEL"
    WATER_LEVEL = "WATER_LEVEL"
    DEPTH = "DEPTH"
    DEPTH_TIME_STEP = "DEPTH_TIME_STEP"
    SNAP_TOLERANCE = "SNAP_TOLERANCE"
    OUTPUT = "OUTPUT"

    NAME = "vesselroute"
    DISPLAY_NAME = "Vessel route on a mesh"
    GROUP = "Navigation"
    GROUP_ID = "navigation"
    HELP = (
        "<p>The route of a vessel between two points over a mesh, in water deep enough all the way: the "
        "job AutoMesh was made for (ROAMS's routing toolbox searches the nodal connectivity of a "
        "finite-element mesh with A*). A node is navigable where its water depth is at least the draft "
        "plus the under-keel clearance; the route is the shortest path over navigable edges (A*, the "
        "straight-line distance as its heuristic), then pulled straight inside the elements whose three "
        "nodes are navigable (depth is linear inside an element, so such an element is deep enough "
        "everywhere). The controlling depth is the deepest water that links the two points at all: the "
        "bottleneck of the best passage. When no route exists the error names it and where it is.</p>"
        "<h3>Parameters</h3><ul>"
        "<li>MESH: a mesh layer or an AdH/SMS .2dm/.3dm file, as generatemesh writes it (z: bed elevation).</li>"
        "<li>START, END: the two points, in any CRS.</li>"
        "<li>DRAFT (m), UNDER_KEEL (m, default 0.5), WATER_LEVEL (m above the mesh's datum, default 0): "
        "the water depth at a node is WATER_LEVEL minus its bed elevation.</li>"
        "<li>DEPTH (optional): a dataset group of the mesh layer with the water depth at its vertices (for "
        "example the depth AdH computed, loaded in QGIS), used instead of WATER_LEVEL minus the bed; "
        "DEPTH_TIME_STEP: its time step (0 the first, -1 the last).</li>"
        "<li>SNAP_TOLERANCE (m, default 0): a START or END on land, in shallows or outside the mesh is "
        "moved to the nearest navigable node when it is at most this far (the log says how far); else it "
        "is an error that gives the distance.</li></ul>"
        "<h3>Outputs</h3><ul><li>OUTPUT: the route as a line in the mesh's CRS, with length, min_depth (the "
        "smallest depth along it), draft, under_keel and controlling_depth.</li>"
        "<li>LENGTH, MIN_DEPTH, CONTROLLING_DEPTH.</li></ul>"
    )

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterMeshLayer(self.MESH, self.tr("Mesh (layer or .2dm/.3dm file)")))
        self.addParameter(QgsProcessingParameterPoint(self.START, self.tr("Start point")))
        self.addParameter(QgsProcessingParameterPoint(self.END, self.tr("End point")))
        self.addParameter(QgsProcessingParameterNumber(
            self.DRAFT, self.tr("Draft of the vessel (m)"), type=compat.NUMBER_DOUBLE, minValue=0.0, defaultValue=2.0))
        self.addParameter(QgsProcessingParameterNumber(
            self.UNDER_KEEL, self.tr("Under-keel clearance (m)"), type=compat.NUMBER_DOUBLE, minValue=0.0, defaultValue=0.5))
        self.addParameter(QgsProcessingParameterNumber(
            self.WATER_LEVEL, self.tr("Water level above the mesh's datum (m)"), type=compat.NUMBER_DOUBLE,
            defaultValue=0.0))
        self.addParameter(QgsProcessingParameterMeshDatasetGroups(
            self.DEPTH, self.tr("Water depth dataset of the mesh (instead of water level minus bed)"),
            self.MESH, optional=True))
        step = QgsProcessingParameterNumber(
            self.DEPTH_TIME_STEP, self.tr("Time step of the depth dataset (0 the first, -1 the last)"),
            type=compat.NUMBER_INTEGER, defaultValue=-1)
        snap = QgsProcessingParameterNumber(
            self.SNAP_TOLERANCE, self.tr("Snap START and END to the nearest navigable node within (m)"),
            type=compat.NUMBER_DOUBLE, minValue=0.0, defaultValue=0.0)
        for parameter in (step, snap):
            parameter.setFlags(parameter.flags() | compat.PARAMETER_ADVANCED)
            self.addParameter(parameter)
        self.addParameter(QgsProcessingParameterFeatureSink(self.OUTPUT, self.tr("Route"), compat.SOURCE_LINE))
        self.addOutput(QgsProcessingOutputNumber("LENGTH", self.tr("Length of the route")))
        self.addOutput(QgsProcessingOutputNumber("MIN_DEPTH", self.tr("Smallest depth along the route")))
        self.addOutput(QgsProcessingOutputNumber("CONTROLLING_DEPTH", self.tr("Controlling depth")))

    def run_algorithm(self, parameters, context, feedback):
        layer = self.parameterAsMeshLayer(parameters, self.MESH, context)
        mesh = read_mesh_layer(layer, layer.crs() if layer is not None else QgsCoordinateReferenceSystem(), feedback)
        crs = qgis_crs(mesh.crs)  # the layer's CRS, else the .prj beside its file
        if not crs.isValid():
            raise QgsProcessingException("the mesh has no CRS (and no .prj beside its file); set it in the mesh layer's "
                                         "properties, so that START and END can be placed on it")
        start = self.parameterAsPoint(parameters, self.START, context, crs)
        end = self.parameterAsPoint(parameters, self.END, context, crs)
        draft = self.parameterAsDouble(parameters, self.DRAFT, context)
        under_keel = self.parameterAsDouble(parameters, self.UNDER_KEEL, context)
        # QGIS reads this parameter type with a static method of its own (as its mesh algorithms do).
        groups = QgsProcessingParameterMeshDatasetGroups.valueAsDatasetGroup(parameters.get(self.DEPTH)) \
            if parameters.get(self.DEPTH) not in (None, "", []) else []
        depth = None
        if groups:
            depth = mesh_vertex_values(layer, groups[0],
                                       self.parameterAsInt(parameters, self.DEPTH_TIME_STEP, context))
        feedback.pushInfo(f"mesh: {mesh.nodes.shape[0]} nodes, {mesh.triangles.shape[0]} elements")
        route = vessel_route(mesh, (start.x(), start.y()), (end.x(), end.y()), draft=draft, under_keel=under_keel,
                             water_level=self.parameterAsDouble(parameters, self.WATER_LEVEL, context), depth=depth,
                             snap_tolerance=self.parameterAsDouble(parameters, self.SNAP_TOLERANCE, context))
        for label, distance in zip(("start", "end"), route.snapped):
            if distance > 0:
                feedback.pushInfo(f"the {label} point was moved {distance:.1f} m to the nearest navigable node")
        x, y = route.controlling_at
        feedback.pushInfo(f"route: {route.length:.0f} m, {len(route.path)} vertices; smallest depth along it "
                          f"{route.min_depth:.2f} m; controlling depth {route.controlling_depth:.2f} m at ({x:.1f}, {y:.1f})")
        sink, destination = self.sink(parameters, self.OUTPUT, context, fields_of(ROUTE_FIELDS), compat.WKB_LINESTRING, crs)
        write_route(sink, route, draft, under_keel)
        style_on_load(context, destination, style_route_layer)
        return {self.OUTPUT: destination, "LENGTH": route.length, "MIN_DEPTH": route.min_depth,
                "CONTROLLING_DEPTH": route.controlling_depth}
