"""automesh:importadh: read an AdH / SMS 2DM mesh file into triangle and node layers."""

from __future__ import annotations

from pathlib import Path

from qgis.core import (
    QgsProcessingOutputNumber,
    QgsProcessingParameterCrs,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterFile,
)

from ..core import adh
from . import compat
from .adapter.crs import crs_for_core, qgis_crs
from .adapter.writers import FILE_NODE_FIELDS, fields_of, triangle_output, write_nodes
from .base import AutoMeshAlgorithm
from .styles import style_mesh_triangles, style_on_load


class ImportAdh(AutoMeshAlgorithm):
    INPUT = "INPUT"
    CRS = "CRS"
    OUTPUT_MESH = "OUTPUT_MESH"
    OUTPUT_NODES = "OUTPUT_NODES"

    NAME = "importadh"
    DISPLAY_NAME = "Import AdH mesh"
    GROUP = "AdH files"
    GROUP_ID = "adhfiles"
    HELP = (
        "<p>Reads an AdH or SMS mesh file (.2dm or .3dm: ND, E3T and E4Q cards; quads are split into "
        "two triangles) into a triangle layer and a node layer, for checking meshes made here or "
        "elsewhere (element quality is computed for every triangle).</p>"
        "<h3>Parameters</h3><ul><li>INPUT: the mesh file.</li><li>CRS: its CRS; empty = the .prj "
        "beside it, if there is one.</li></ul>"
        "<h3>Outputs</h3><ul><li>OUTPUT_MESH: triangles with element_id, n1, n2, n3, material, area, "
        "min_angle, aspect_ratio.</li><li>OUTPUT_NODES: nodes with node_id and z as in the file "
        "(bed elevation for AdH).</li></ul>"
    )

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFile(
            self.INPUT, self.tr("AdH / SMS mesh file"), behavior=compat.FILE_BEHAVIOUR_FILE,
            fileFilter="Mesh files (*.2dm *.3dm *.2DM *.3DM);;All files (*)"))
        self.addParameter(QgsProcessingParameterCrs(self.CRS, self.tr("CRS of the mesh (empty: from the .prj)"), optional=True))
        self.addParameter(QgsProcessingParameterFeatureSink(self.OUTPUT_MESH, self.tr("Mesh triangles"), compat.SOURCE_POLYGON))
        self.addParameter(QgsProcessingParameterFeatureSink(self.OUTPUT_NODES, self.tr("Mesh nodes"), compat.SOURCE_POINT))
        self.addOutput(QgsProcessingOutputNumber("NODE_COUNT", self.tr("Nodes")))
        self.addOutput(QgsProcessingOutputNumber("ELEMENT_COUNT", self.tr("Elements")))

    def run_algorithm(self, parameters, context, feedback):
        path = Path(self.parameterAsFile(parameters, self.INPUT, context))
        requested = self.parameterAsCrs(parameters, self.CRS, context)
        mesh = adh.read(path, crs=crs_for_core(requested) if requested.isValid() else None)
        crs = qgis_crs(mesh.crs)
        if not requested.isValid():
            feedback.pushInfo(f"CRS from {path.with_suffix('.prj').name}: {crs.authid() or crs.description()}"
                              if crs.isValid() else "no CRS given and no .prj found: the layers have no CRS")
        feedback.pushInfo(mesh.summary())
        mesh_id = triangle_output(self, parameters, self.OUTPUT_MESH, context, mesh, crs, feedback)
        node_sink, nodes_id = self.sink(parameters, self.OUTPUT_NODES, context, fields_of(FILE_NODE_FIELDS),
                                        compat.WKB_POINT_Z, crs)
        write_nodes(node_sink, mesh, sources=False)
        style_on_load(context, mesh_id, style_mesh_triangles)
        return {self.OUTPUT_MESH: mesh_id, self.OUTPUT_NODES: nodes_id,
                "NODE_COUNT": int(mesh.nodes.shape[0]), "ELEMENT_COUNT": int(mesh.triangles.shape[0])}
