"""automesh:detectboundary: steps 1 to 3, the boundary polygon of a scatter set."""

from __future__ import annotations

from qgis.core import QgsProcessingOutputNumber, QgsProcessingParameterFeatureSink

from ..core import find_boundary
from . import compat
from .adapter.feedback import core_progress, multi_step
from .adapter.points import read_scatter
from .adapter.readers import read_shoreline
from .adapter.writers import BOUNDARY_FIELDS, fields_of, write_boundary
from .base import AutoMeshAlgorithm
from .parameters import (
    BoundaryParameterNames,
    ScatterParameterNames,
    add_boundary_parameters,
    add_scatter_parameters,
    boundary_choice,
)
from .shoreline_parameters import SHORELINE_HELP, ShorelineParameterNames, add_shoreline_parameters
from .styles import style_boundary_layer, style_on_load


class DetectBoundary(ScatterParameterNames, BoundaryParameterNames, ShorelineParameterNames, AutoMeshAlgorithm):
    OUTPUT = "OUTPUT"

    NAME = "detectboundary"
    DISPLAY_NAME = "Detect scatter set boundary"
    GROUP = "Step by step"
    GROUP_ID = "stepbystep"
    HELP = (
        "<p>Steps 1 to 3 of CHETN-VI-47: reads the depth nodes and traces the polygon round them, "
        "with its vertices at nodes. Chain it with <i>Mesh nodes within a boundary</i> (the polygon "
        "may be edited by hand in between) and <i>Export AdH mesh</i>; the model <i>AutoMesh step by "
        "step</i> does exactly that.</p>"
        "<h3>Parameters</h3><ul>"
        "<li>INPUT, Z_FIELD, TARGET_CRS: as in <i>Generate mesh from scatter set</i>. Nodes without a "
        "depth and repeated positions are left out, as there.</li>"
        "<li>BOUNDARY_METHOD: 0 = CHETN-VI-47 boundary tracing (one ring); 1 = adaptive (default: "
        "islands as holes, separate water bodies as separate polygons). TIGHTNESS: the adaptive "
        "method's knob, 1 by default.</li>"
        + SHORELINE_HELP + "</ul>"
        "<h3>Outputs</h3><ul><li>OUTPUT: one polygon per part (fields part, nodes, holes, area, "
        "perimeter), in the target CRS, z of the nodes kept.</li></ul>"
    )

    def initAlgorithm(self, config=None):  # noqa: N802
        add_scatter_parameters(self)
        add_boundary_parameters(self)
        add_shoreline_parameters(self, breaklines=False)
        self.addParameter(QgsProcessingParameterFeatureSink(self.OUTPUT, self.tr("Boundary"), compat.SOURCE_POLYGON))
        self.addOutput(QgsProcessingOutputNumber("BOUNDARY_NODE_COUNT", self.tr("Boundary nodes")))

    def run_algorithm(self, parameters, context, feedback):
        method, tightness = boundary_choice(self, parameters, context)
        steps = multi_step(3, feedback)
        steps.setCurrentStep(0)
        points = read_scatter(self, parameters, context, steps)
        shoreline = read_shoreline(self, parameters, points.crs, context, steps)
        steps.setCurrentStep(1)
        found = find_boundary(points.xyz, method, tightness=tightness, progress=core_progress(steps),
                              shoreline=shoreline)
        steps.setCurrentStep(2)
        sink, dest = self.sink(parameters, self.OUTPUT, context, fields_of(BOUNDARY_FIELDS),
                               compat.WKB_POLYGON_Z, points.crs)
        write_boundary(sink, found.polygon)
        style_on_load(context, dest, style_boundary_layer)
        feedback.pushInfo(f"boundary: {found.nodes.size} boundary nodes of {points.xyz.shape[0]}")
        return {self.OUTPUT: dest, "BOUNDARY_NODE_COUNT": int(found.nodes.size)}
