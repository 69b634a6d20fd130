"""The outputs every meshing algorithm gives: boundary, mesh, dropped points, mesh nodes and the
AdH file (their definitions, and their writing from a core Mesh)."""

from __future__ import annotations

from qgis.core import (
    QgsProcessingOutputNumber,
    QgsProcessingOutputString,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterFileDestination,
)

from . import compat
from .adapter.writers import (
    BOUNDARY_FIELDS,
    DROPPED_FIELDS,
    NODE_FIELDS,
    dropped_count,
    fields_of,
    triangle_output,
    write_boundary,
    write_dropped,
    write_nodes,
)
from .parameters import MESH_FILE_FILTER
from .styles import style_boundary_layer, style_dropped_layer, style_mesh_triangles, style_on_load


class MeshOutputNames:
    """The outputs of every meshing algorithm (:func:`add_mesh_outputs`)."""

    OUTPUT_BOUNDARY = "OUTPUT_BOUNDARY"
    OUTPUT_MESH = "OUTPUT_MESH"
    OUTPUT_DROPPED = "OUTPUT_DROPPED"
    OUTPUT_NODES = "OUTPUT_NODES"
    OUTPUT_ADH = "OUTPUT_ADH"


def add_mesh_outputs(alg, dropped: str = "Dropped nodes", nodes: str = "Mesh nodes (AdH id and input row)",
                     adh: bool = True) -> None:
    """OUTPUT_BOUNDARY, OUTPUT_MESH, OUTPUT_DROPPED, OUTPUT_NODES, OUTPUT_ADH (where ``adh``) and the
    counts."""
    alg.addParameter(QgsProcessingParameterFeatureSink(
        alg.OUTPUT_BOUNDARY, alg.tr("Boundary"), compat.SOURCE_POLYGON, optional=True, createByDefault=True))
    alg.addParameter(QgsProcessingParameterFeatureSink(alg.OUTPUT_MESH, alg.tr("Mesh"), compat.SOURCE_POLYGON))
    alg.addParameter(QgsProcessingParameterFeatureSink(
        alg.OUTPUT_DROPPED, alg.tr(dropped), compat.SOURCE_POINT, optional=True, createByDefault=True))
    alg.addParameter(QgsProcessingParameterFeatureSink(
        alg.OUTPUT_NODES, alg.tr(nodes), compat.SOURCE_POINT, optional=True, createByDefault=False))
    if adh:
        alg.addParameter(QgsProcessingParameterFileDestination(
            alg.OUTPUT_ADH, alg.tr("AdH mesh file (.2dm or .3dm, with .hot, .bc and .prj)"),
            MESH_FILE_FILTER, optional=True, createByDefault=False))
    alg.addOutput(QgsProcessingOutputNumber("NODE_COUNT", alg.tr("Nodes in the mesh")))
    alg.addOutput(QgsProcessingOutputNumber("ELEMENT_COUNT", alg.tr("Elements")))
    alg.addOutput(QgsProcessingOutputNumber("DROPPED_COUNT", alg.tr(dropped)))
    alg.addOutput(QgsProcessingOutputString("OUTPUT_CRS", alg.tr("CRS of the outputs")))


def write_mesh_outputs(alg, parameters, context, mesh, points, target, feedback, dropped_name: str = "dropped nodes"):
    """Write the layers of ``mesh`` (in ``target``) that the caller asked for; ``points``: the
    PointSet the dropped rows refer to. Returns the results dict (without OUTPUT_ADH)."""
    boundary_sink, boundary_id = alg.sink(parameters, alg.OUTPUT_BOUNDARY, context, fields_of(BOUNDARY_FIELDS),
                                          compat.WKB_POLYGON_Z, target)
    if boundary_sink is not None:
        write_boundary(boundary_sink, mesh.boundary)
    mesh_id = triangle_output(alg, parameters, alg.OUTPUT_MESH, context, mesh, target, feedback)
    dropped_sink, dropped_id = alg.sink(parameters, alg.OUTPUT_DROPPED, context, fields_of(DROPPED_FIELDS),
                                        compat.WKB_POINT_Z, target)
    if dropped_sink is not None:
        write_dropped(dropped_sink, mesh, points, name=dropped_name)
    node_sink, nodes_id = alg.sink(parameters, alg.OUTPUT_NODES, context, fields_of(NODE_FIELDS),
                                   compat.WKB_POINT_Z, target)
    if node_sink is not None:
        write_nodes(node_sink, mesh)
    for dest, style in ((boundary_id, style_boundary_layer), (mesh_id, style_mesh_triangles),
                        (dropped_id, style_dropped_layer)):
        style_on_load(context, dest, style)
    return {
        alg.OUTPUT_BOUNDARY: boundary_id, alg.OUTPUT_MESH: mesh_id, alg.OUTPUT_DROPPED: dropped_id,
        alg.OUTPUT_NODES: nodes_id, "NODE_COUNT": int(mesh.nodes.shape[0]),
        "ELEMENT_COUNT": int(mesh.triangles.shape[0]), "DROPPED_COUNT": dropped_count(mesh, points),
        "OUTPUT_CRS": target.authid(),
    }
