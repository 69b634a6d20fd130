"""automesh:meshwithinboundary: steps 4 to 6 inside a boundary polygon layer."""

from __future__ import annotations

from dataclasses import replace

from qgis.core import QgsProcessingParameterFeatureSource

from ..core import mesh_within_boundary
from ..core.remesh import quality_mesh
from . import compat
from .adapter.cluster import cluster_choice
from .adapter.crs import crs_for_core
from .adapter.feedback import core_progress, multi_step
from .adapter.points import read_scatter
from .adapter.raster import read_depth_raster
from .adapter.readers import read_breaklines, read_polygons, read_shoreline
from .base import AutoMeshAlgorithm
from .mesh_outputs import MeshOutputNames, add_mesh_outputs, write_mesh_outputs
from .parameters import (
    QUALITY_HELP,
    FilterParameterNames,
    QualityParameterNames,
    ScatterParameterNames,
    add_filter_parameters,
    add_numbering_parameter,
    add_quality_parameters,
    add_scatter_parameters,
    check_mesh_parameters,
    filter_choice,
    numbering_choice,
    quality_choice,
)
from .shoreline_parameters import (
    BREAKLINES_HELP,
    DEPTH_RASTER_HELP,
    SHORELINE_HELP,
    ShorelineParameterNames,
    add_shoreline_parameters,
)


class MeshWithinBoundary(ScatterParameterNames, FilterParameterNames, ShorelineParameterNames, QualityParameterNames,
                         MeshOutputNames, AutoMeshAlgorithm):
    BOUNDARY = "BOUNDARY"
    NUMBERING = "NUMBERING"

    NAME = "meshwithinboundary"
    DISPLAY_NAME = "Mesh nodes within a boundary"
    GROUP = "Step by step"
    GROUP_ID = "stepbystep"
    HELP = (
        "<p>Steps 4 to 6 of CHETN-VI-47 inside a given boundary: Delaunay triangulation of the nodes "
        "inside the polygon, then the element filter, then element numbering. The boundary may come "
        "from <i>Detect scatter set boundary</i>, or be drawn or edited by hand.</p>"
        "<h3>Parameters</h3><ul>"
        "<li>INPUT, Z_FIELD, TARGET_CRS: as in <i>Generate mesh from scatter set</i>.</li>"
        "<li>BOUNDARY: polygon layer; all its features together are the domain. Nodes outside are "
        "dropped (reason: outside the boundary polygon). Nodes on its rings are the boundary nodes "
        "of the paper's filter.</li>"
        "<li>FILTER: 0 = delete elements with three boundary nodes, 1 = keep elements whose centroid "
        "is inside the boundary (default).</li><li>MATERIAL: material number (>= 1).</li>"
        "<li>NUMBERING: 0 = nodes numbered for a small bandwidth (default), 1 = input order.</li>"
        + SHORELINE_HELP.replace("inside the model area", "inside the boundary polygon (the model area)")
        + DEPTH_RASTER_HELP + BREAKLINES_HELP
        + QUALITY_HELP.replace("the water domain", "the boundary polygon") + "</ul>"
        "<h3>Outputs</h3><ul><li>OUTPUT_BOUNDARY: the polygon meshed (the boundary, inside WATER and "
        "outside LAND; with NODES=1 the quality mesh's own outline).</li><li>OUTPUT_MESH: triangles with "
        "element_id, n1, n2, n3 (AdH node ids), material, area, min_angle, aspect_ratio.</li><li>OUTPUT_DROPPED: "
        "the nodes in no element, with node_id (input number), fid, z and reason.</li><li>OUTPUT_NODES "
        "(optional): one point per mesh node with its AdH node_id, input_row, z, depth_source and "
        "data_distance (as in <i>Generate mesh from scatter set</i>).</li></ul>"
    )

    def initAlgorithm(self, config=None):  # noqa: N802
        add_scatter_parameters(self)
        self.addParameter(QgsProcessingParameterFeatureSource(
            self.BOUNDARY, self.tr("Boundary polygon layer"), [compat.SOURCE_POLYGON]))
        add_filter_parameters(self)
        add_shoreline_parameters(self, depth_raster=True)
        add_quality_parameters(self)
        add_numbering_parameter(self)
        add_mesh_outputs(self, adh=False)

    def checkParameterValues(self, parameters, context):  # noqa: N802
        ok, message = check_mesh_parameters(self, parameters, context)
        return (ok, message) if not ok else super().checkParameterValues(parameters, context)

    def run_algorithm(self, parameters, context, feedback):
        quality = quality_choice(self, parameters, context)
        numbering = numbering_choice(self, parameters, context)
        boundary_source = self.parameterAsSource(parameters, self.BOUNDARY, context)
        rule, material = filter_choice(self, parameters, context)
        steps = multi_step(3, feedback)
        steps.setCurrentStep(0)
        points = read_scatter(self, parameters, context, steps)
        polygon = read_polygons(boundary_source, points.crs, context, feedback=steps)
        shoreline = read_shoreline(self, parameters, points.crs, context, steps)
        if parameters.get(self.DEPTH_RASTER) and not quality:
            feedback.pushInfo("DEPTH_RASTER is read with NODES=1 only: with NODES=0 the nodes are the soundings")
        raster, shoreline = read_depth_raster(self, parameters, context, points.crs, [points.xyz, polygon], shoreline,
                                              steps) if quality else (None, shoreline)
        breaklines = read_breaklines(self, parameters, points.crs, context)
        steps.setCurrentStep(1)
        progress = core_progress(steps)
        mesh = mesh_within_boundary(points.xyz, polygon, filter=rule, material=material,
                                    progress=progress.step(0.0, 0.3) if quality else progress,
                                    crs=crs_for_core(points.crs), numbering=numbering, shoreline=shoreline,
                                    breaklines=None if quality else breaklines)
        if quality:
            feedback.pushInfo(f"soundings mesh: {mesh.summary()}")
            # The boundary drawn is the model area: the shoreline's water inside it, its edge the shore.
            model = replace(shoreline, extent=polygon) if shoreline is not None else None
            mesh = quality_mesh(mesh, domain=mesh.boundary, options=quality, material=material, numbering=numbering,
                                progress=progress.step(0.3, 1.0), breaklines=breaklines, shoreline=model,
                                raster=raster, cluster=cluster_choice())
        feedback.pushInfo(f"mesh: {mesh.summary()}")
        steps.setCurrentStep(2)
        return write_mesh_outputs(self, parameters, context, mesh, points, points.crs, steps)
