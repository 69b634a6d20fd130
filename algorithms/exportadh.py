"""automesh:exportadh: a mesh triangle layer to AdH files (mesh, hotstart, boundary conditions)."""

from __future__ import annotations

from typing import Dict, List, Tuple

import numpy as np
from qgis.core import (
    QgsFeatureRequest,
    QgsProcessingException,
    QgsProcessingOutputFile,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterNumber,
)

from ..core.triangulate import signed_areas
from . import compat
from .adh_output import export_adh_files
from .base import DEPTH_OPTIONS, AutoMeshAlgorithm
from .generatemesh import MESH_FILE_FILTER, add_adh_parameters
from .layers import crs_for_core


def read_triangle_layer(source, default_material: int, feedback) -> Tuple[np.ndarray, np.ndarray, np.ndarray, List[str]]:
    """``(nodes (N, 3), triangles (M, 3) 0-based, materials (M,), notes)`` from a triangle layer.

    With fields n1, n2, n3 the node ids come from them (the numbering of the AutoMesh outputs);
    otherwise nodes are the distinct vertex positions. Ids are made contiguous and triangles
    counter-clockwise; what was changed is listed in ``notes``.
    """
    fields = source.fields()
    id_fields = [fields.lookupField(name) for name in ("n1", "n2", "n3")]
    has_ids = all(i >= 0 for i in id_fields)
    material_field = fields.lookupField("material")
    positions: Dict[int, Tuple[float, float, float]] = {}
    by_position: Dict[Tuple[float, float], int] = {}
    triangles: List[Tuple[int, int, int]] = []
    materials: List[int] = []
    for number, feature in enumerate(source.getFeatures(QgsFeatureRequest())):
        if number % 10000 == 0 and feedback.isCanceled():
            raise QgsProcessingException("the run was cancelled; nothing was written")
        geometry = feature.geometry()
        if geometry is None or geometry.isNull() or geometry.isEmpty():
            raise QgsProcessingException(
                f"feature {feature.id()} of the mesh layer has no geometry; delete it or redraw the triangle")
        vertices = [(v.x(), v.y(), v.z() if v.is3D() else float("nan")) for v in geometry.vertices()]
        if len(vertices) == 4 and vertices[0][:2] == vertices[-1][:2]:
            vertices = vertices[:3]
        if len(vertices) != 3:
            raise QgsProcessingException(
                f"feature {feature.id()} of the mesh layer is not a triangle ({len(vertices)} vertices); "
                "AdH meshes here are made of triangles only")
        if has_ids:
            try:
                ids = [int(feature.attribute(i)) for i in id_fields]
            except (TypeError, ValueError):
                raise QgsProcessingException(f"feature {feature.id()} has an empty n1, n2 or n3; fill in its node ids") from None
        else:
            ids = [by_position.setdefault(v[:2], len(by_position) + 1) for v in vertices]
        for node_id, vertex in zip(ids, vertices):
            known = positions.setdefault(node_id, vertex)
            if abs(known[0] - vertex[0]) > 1e-6 or abs(known[1] - vertex[1]) > 1e-6:
                raise QgsProcessingException(
                    f"node {node_id} has two positions in the mesh layer ({known[0]}, {known[1]}) and "
                    f"({vertex[0]}, {vertex[1]}); fix the edited triangles so that shared nodes coincide")
        triangles.append(tuple(ids))
        value = feature.attribute(material_field) if material_field >= 0 else None
        try:
            materials.append(int(value) if value is not None else default_material)
        except (TypeError, ValueError):
            materials.append(default_material)
    if not triangles:
        raise QgsProcessingException("the mesh layer has no triangles; run 'Mesh nodes within a boundary' first")
    notes: List[str] = []
    ids = np.array(sorted(positions))
    if not np.array_equal(ids, np.arange(1, ids.size + 1)):
        notes.append(f"node ids renumbered 1..{ids.size} (the layer's ids had gaps)")
    index = {int(node_id): k for k, node_id in enumerate(ids)}
    nodes = np.array([positions[int(i)] for i in ids], dtype=np.float64)
    tri = np.array([[index[a], index[b], index[c]] for a, b, c in triangles], dtype=np.int64)
    clockwise = signed_areas(nodes[:, :2] - nodes[:, :2].mean(axis=0), tri) < 0
    if clockwise.any():
        tri[clockwise, 1], tri[clockwise, 2] = tri[clockwise, 2], tri[clockwise, 1].copy()
        notes.append(f"{int(clockwise.sum())} clockwise triangles turned counter-clockwise")
    if np.isnan(nodes[:, 2]).any():
        raise QgsProcessingException(
            "the mesh layer's vertices have no Z (depth); export the mesh output of AutoMesh, which keeps z")
    return nodes, tri, np.array(materials, dtype=np.int64), notes


class ExportAdh(AutoMeshAlgorithm):
    INPUT = "INPUT"
    MATERIAL = "MATERIAL"
    DEPTH_CONVENTION = "DEPTH_CONVENTION"
    WATER_SURFACE = "WATER_SURFACE"
    OUTPUT = "OUTPUT"

    NAME = "exportadh"
    DISPLAY_NAME = "Export AdH mesh"
    GROUP = "AdH files"
    GROUP_ID = "adhfiles"
    HELP = (
        "<p>Writes a triangle mesh layer as the input files of an Adaptive Hydraulics (AdH) run: the "
        "mesh (BASE.2dm or BASE.3dm), the hotstart BASE.hot (initial depth per node), a boundary-"
        "condition skeleton BASE.bc (still water, closed walls, Manning friction, the boundary rings "
        "as edge strings) and BASE.prj. Run it with <code>adh BASE</code>. AdH 4.31 and later read a "
        "2D mesh from BASE.2dm; older AdH and SMS projects name it BASE.3dm.</p>"
        "<h3>Parameters</h3><ul>"
        "<li>INPUT: triangles, such as the mesh output of AutoMesh (node ids from n1, n2, n3); any "
        "other triangle layer with Z works too (nodes are its distinct vertices). Projected CRS in "
        "metres.</li><li>MATERIAL: material where the layer has no material field.</li>"
        "<li>DEPTH_CONVENTION: 0 = z is depth, positive down (negated to bed elevation); 1 = z is bed "
        "elevation.</li><li>WATER_SURFACE: still-water elevation for the hotstart.</li></ul>"
        "<h3>Outputs</h3><ul><li>OUTPUT: the mesh file, loaded as a mesh layer; HOTSTART, "
        "BOUNDARY_CONDITIONS and PRJ: the other files.</li></ul>"
    )

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFeatureSource(
            self.INPUT, self.tr("Mesh triangle layer"), [compat.SOURCE_POLYGON]))
        self.addParameter(QgsProcessingParameterNumber(
            self.MATERIAL, self.tr("Material where the layer has none"), type=compat.NUMBER_INTEGER,
            defaultValue=1, minValue=1))
        add_adh_parameters(self, advanced=False)
        self.addParameter(QgsProcessingParameterFileDestination(
            self.OUTPUT, self.tr("AdH mesh file"), MESH_FILE_FILTER))
        self.addOutput(QgsProcessingOutputFile("HOTSTART", self.tr("Hotstart file (.hot)")))
        self.addOutput(QgsProcessingOutputFile("BOUNDARY_CONDITIONS", self.tr("Boundary conditions (.bc)")))
        self.addOutput(QgsProcessingOutputFile("PRJ", self.tr("Projection file (.prj)")))

    def run_algorithm(self, parameters, context, feedback):
        source = self.parameterAsSource(parameters, self.INPUT, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, self.INPUT))
        crs = source.sourceCrs()
        if not crs.isValid():
            raise QgsProcessingException("the mesh layer has no CRS; set it in the layer's properties")
        if crs.isGeographic():
            raise QgsProcessingException(
                "the mesh layer is in degrees; AdH needs a projected CRS in metres: reproject it "
                "(e.g. 'Reproject layer' to the UTM zone) or remesh with a TARGET_CRS")
        material = self.parameterAsInt(parameters, self.MATERIAL, context)
        positive_down = DEPTH_OPTIONS[self.parameterAsEnum(parameters, self.DEPTH_CONVENTION, context)][0]
        surface = self.parameterAsDouble(parameters, self.WATER_SURFACE, context)
        path = self.parameterAsFileOutput(parameters, self.OUTPUT, context)
        nodes, triangles, materials, notes = read_triangle_layer(source, material, feedback)
        for note in notes:
            feedback.pushWarning(note) if hasattr(feedback, "pushWarning") else feedback.pushInfo(note)
        feedback.pushInfo(f"{nodes.shape[0]} nodes, {triangles.shape[0]} elements")
        files = export_adh_files(path, nodes, triangles, materials, crs=crs, crs_text=crs_for_core(crs),
                                 depth_positive_down=positive_down, water_surface=surface,
                                 context=context, feedback=feedback)
        return {self.OUTPUT: files["mesh"], "HOTSTART": files["hot"],
                "BOUNDARY_CONDITIONS": files["bc"], "PRJ": files.get("prj", "")}
