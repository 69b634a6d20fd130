"""The other layers an algorithm reads: polygons (a boundary, WATER, LAND), breaklines, open
boundary lines with their fields, a triangle layer, a mesh layer and its datasets."""

from __future__ import annotations

import math
from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np
import shapely
from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsFeatureRequest,
    QgsProcessingException,
)

from ...core import open_boundaries
from ...core.bulk import collector_paused
from ...core.mesh import Mesh
from .. import compat
from .crs import crs_for_core
from .feedback import CHECK_EVERY, check_cancelled
from .points import is_null


def _read_geometries(source, target: QgsCoordinateReferenceSystem, context, feedback=None) -> list:
    """The non-empty geometries of ``source`` in ``target``, as shapely geometries (with Z);
    ``feedback`` hears how far it is, and may cancel."""
    request = QgsFeatureRequest()
    request.setNoAttributes()
    request.setDestinationCrs(target, context.transformContext())
    parts = []
    total = max(source.featureCount(), 1)
    for number, feature in enumerate(source.getFeatures(request)):
        if feedback is not None and number % 100 == 0:
            check_cancelled(feedback)
            feedback.setProgress(100.0 * number / total)
        geometry = feature.geometry()
        if geometry is None or geometry.isNull() or geometry.isEmpty():
            continue
        parts.append(shapely.from_wkb(bytes(geometry.asWkb())))
    return parts


def read_polygons(source, target: QgsCoordinateReferenceSystem, context, name: str = "BOUNDARY", feedback=None):
    """The union of a polygon layer's features as one shapely geometry in ``target``; a clear
    error for a layer of other geometries, with no polygon, or with invalid polygons."""
    if source is None:
        raise QgsProcessingException(f"the {name} layer could not be opened; choose a polygon layer")
    parts = _read_geometries(source, target, context, feedback)
    kinds = sorted({p.geom_type for p in parts if p.geom_type not in ("Polygon", "MultiPolygon")})
    if kinds:
        raise QgsProcessingException(f"the {name} layer must hold polygons, but it holds {', '.join(kinds)}; "
                                     "choose a polygon layer")
    if not parts:
        raise QgsProcessingException(f"the {name} layer has no polygon; choose a layer with polygons")
    parts = shapely.force_2d(np.asarray(parts, dtype=object))
    invalid = ~shapely.is_valid(parts)
    if invalid.any():
        reason = shapely.is_valid_reason(parts[np.flatnonzero(invalid)[0]])
        raise QgsProcessingException(f"the {name} layer has {int(invalid.sum())} invalid polygon(s) ({reason}); "
                                     "run 'Fix geometries' on it first")
    if feedback is not None:
        feedback.pushInfo(f"{name}: {parts.size:,} polygons, {int(shapely.get_num_coordinates(parts).sum()):,} vertices"
                          + (", joined into one" if parts.size > 1 else ""))
    return shapely.union_all(parts)


def read_shoreline(alg, parameters, target: QgsCoordinateReferenceSystem, context, feedback=None):
    """The ``Shoreline`` of ``alg``'s optional WATER and LAND polygon layers, or None."""
    from ...core.shoreline import Shoreline

    layers = {}
    for name in (alg.WATER, alg.LAND, getattr(alg, "EXTENT", None)):
        if name and parameters.get(name):
            layers[name] = read_polygons(alg.parameterAsSource(parameters, name, context), target, context, name,
                                         feedback)
    if not layers:
        return None
    try:
        return Shoreline(water=layers.get(alg.WATER), land=layers.get(alg.LAND), extent=layers.get("EXTENT"))
    except ValueError as error:
        raise QgsProcessingException(str(error)) from None


def read_breaklines(alg, parameters, target: QgsCoordinateReferenceSystem, context) -> List[np.ndarray]:
    """``alg``'s optional BREAKLINES as ``(k, 3)`` arrays in ``target`` (z NaN where the layer
    has no Z); a clear error for a layer that is not of lines."""
    if not parameters.get(alg.BREAKLINES):
        return []
    source = alg.parameterAsSource(parameters, alg.BREAKLINES, context)
    if source is None:
        raise QgsProcessingException("the BREAKLINES layer could not be opened; choose a line layer")
    parts = _read_geometries(source, target, context)
    lines = []
    for geometry in parts:
        if geometry.geom_type not in ("LineString", "MultiLineString"):
            raise QgsProcessingException(f"the BREAKLINES layer must hold lines, but it holds {geometry.geom_type}; "
                                         "choose a line layer")
        for line in getattr(geometry, "geoms", [geometry]):
            coords = shapely.get_coordinates(line, include_z=True)
            if coords.shape[1] == 2 or not shapely.has_z(line):
                coords = np.column_stack([coords[:, :2], np.full(coords.shape[0], math.nan)])
            lines.append(coords)
    if not lines:
        raise QgsProcessingException("the BREAKLINES layer has no line; choose a layer with lines, or leave it empty")
    return lines


def read_open_boundaries(alg, parameters, name: str, target: QgsCoordinateReferenceSystem, context):
    """``(lines, specs)`` of the open-boundary line layer ``name`` in ``target``: each line part
    ``(p, 2)`` and a dict of its fields in open_boundaries.FIELDS (a relative ``series`` path is
    taken from the layer's folder); ``([], [])`` when the parameter is empty."""
    source = alg.parameterAsSource(parameters, name, context)
    if source is None:
        return [], []
    if not compat.is_line_type(source.wkbType()):
        raise QgsProcessingException(f"the {name} layer must hold lines drawn along the mesh edge, "
                                     "not points or polygons (use 'Polygons to lines' on a polygon layer)")
    fields = source.fields()
    present = {key: fields.lookupField(key) for key in open_boundaries.FIELDS if fields.lookupField(key) >= 0}
    if "kind" not in present:
        raise QgsProcessingException(
            f"the {name} layer needs a text field 'kind' ({', '.join(open_boundaries.KINDS)}) and the fields "
            "of each kind: " + "; ".join(open_boundaries.kinds_help().splitlines()))
    folder = None
    layer = alg.parameterAsVectorLayer(parameters, name, context)
    if layer is not None and layer.providerType() == "ogr":
        from qgis.core import QgsProviderRegistry

        path = QgsProviderRegistry.instance().decodeUri("ogr", layer.source()).get("path")
        folder = Path(path).parent if path else None
    request = QgsFeatureRequest()
    request.setDestinationCrs(target, context.transformContext())
    lines, specs = [], []
    for feature in source.getFeatures(request):
        geometry = feature.geometry()
        if geometry is None or geometry.isNull() or geometry.isEmpty():
            continue
        spec = {}
        for key, index in present.items():
            value = feature.attribute(index)
            spec[key] = None if value is None or is_null(value) else value
        if spec.get("series") and folder is not None and not Path(str(spec["series"])).is_absolute():
            spec["series"] = str(folder / str(spec["series"]))
        for part in shapely.get_parts(shapely.from_wkb(bytes(geometry.asWkb()))):
            lines.append(shapely.get_coordinates(part))
            specs.append(spec)
    return lines, specs


def read_triangle_layer(source, feedback) -> Tuple[np.ndarray, Optional[np.ndarray], np.ndarray]:
    """``(corner_xyz (M, 3, 3), corner_ids (M, 3) or None, materials (M,) float)`` of a
    triangle layer: corners with z (NaN where absent), node ids from fields n1, n2, n3 where the
    layer has them (the AutoMesh mesh output), materials from a ``material`` field (NaN where
    absent or empty)."""
    fields = source.fields()
    id_fields = [fields.lookupField(name) for name in ("n1", "n2", "n3")]
    has_ids = all(i >= 0 for i in id_fields)
    material_field = fields.lookupField("material")
    corners: List[List[Tuple[float, float, float]]] = []
    ids: List[List[int]] = []
    materials: List[float] = []
    for number, feature in enumerate(source.getFeatures(QgsFeatureRequest())):
        if number % CHECK_EVERY == 0:
            check_cancelled(feedback)
        geometry = feature.geometry()
        if geometry is None or geometry.isNull() or geometry.isEmpty():
            raise QgsProcessingException(
                f"feature {feature.id()} of the mesh layer has no geometry; delete it or redraw the triangle")
        vertices = [(v.x(), v.y(), v.z() if v.is3D() else math.nan) for v in geometry.vertices()]
        if len(vertices) == 4 and vertices[0][:2] == vertices[-1][:2]:
            vertices = vertices[:3]
        if len(vertices) != 3:
            raise QgsProcessingException(
                f"feature {feature.id()} of the mesh layer is not a triangle ({len(vertices)} vertices); "
                "AdH meshes here are made of triangles only")
        corners.append(vertices)
        if has_ids:
            try:
                ids.append([int(feature.attribute(i)) for i in id_fields])
            except (TypeError, ValueError):
                raise QgsProcessingException(f"feature {feature.id()} has an empty n1, n2 or n3; fill in its node ids") from None
        value = feature.attribute(material_field) if material_field >= 0 else None
        try:
            materials.append(float(value) if value is not None and not is_null(value) else math.nan)
        except (TypeError, ValueError):
            materials.append(math.nan)
    return (np.asarray(corners, dtype=np.float64).reshape(-1, 3, 3),
            np.asarray(ids, dtype=np.int64) if has_ids else None, np.asarray(materials, dtype=np.float64))


def read_mesh_layer(layer, crs: QgsCoordinateReferenceSystem, feedback) -> Mesh:
    """The :class:`Mesh` of a QGIS mesh layer, z its bed elevation: a 2DM/3DM file (what
    AutoMesh writes) through the core's reader, any other mesh through QGIS, its polygons split
    into triangles."""
    from qgis.core import QgsMesh, QgsProviderRegistry

    from ...core import adh
    from ...core.mesh import mesh_from_corners

    if layer is None or not layer.isValid():
        raise QgsProcessingException("the MESH layer could not be opened; choose a mesh layer or an AdH .2dm/.3dm file")
    path = QgsProviderRegistry.instance().decodeUri(layer.providerType(), layer.source()).get("path") or ""
    crs_text = crs_for_core(crs) if crs.isValid() else None
    if path.lower().endswith(adh.MESH_EXTENSIONS) and Path(path).is_file():
        return adh.read(path, crs=crs_text)  # no CRS on the layer: the .prj beside the file, if any
    native = QgsMesh()
    layer.dataProvider().populateMesh(native)
    nodes = np.empty((native.vertexCount(), 3))
    with collector_paused():
        for i in range(native.vertexCount()):
            if i % CHECK_EVERY == 0:
                check_cancelled(feedback)
            vertex = native.vertex(i)
            nodes[i] = (vertex.x(), vertex.y(), vertex.z() if vertex.is3D() else math.nan)
        faces = [native.face(i) for i in range(native.faceCount())]
    triangles = [(face[0], face[k], face[k + 1]) for face in faces for k in range(1, len(face) - 1)]
    if not triangles:
        raise QgsProcessingException("the MESH layer has no faces; route on a 2D mesh of triangles or quads")
    corners = nodes[np.asarray(triangles, dtype=np.int64)]
    mesh, _ = mesh_from_corners(corners, np.asarray(triangles, dtype=np.int64) + 1, crs=crs_text, z_is_depth=False)
    return mesh


def mesh_vertex_values(layer, group: int, time_step: int) -> np.ndarray:
    """``(N,)``: the values of dataset group ``group`` at time step ``time_step`` (-1: the last)
    on the vertices of a mesh layer, e.g. a water depth computed by AdH."""
    from qgis.core import QgsMeshDatasetIndex

    if not 0 <= group < layer.datasetGroupCount():
        raise QgsProcessingException(f"the mesh layer has no dataset group {group}; choose one of its datasets")
    metadata = layer.datasetGroupMetadata(QgsMeshDatasetIndex(group))
    if metadata.dataType() != metadata.DataOnVertices:
        raise QgsProcessingException(f"the dataset '{metadata.name()}' is not defined on the mesh vertices; "
                                     "choose a dataset of depths at the nodes")
    count = layer.datasetCount(QgsMeshDatasetIndex(group))
    index = time_step if time_step >= 0 else count + time_step
    if not 0 <= index < count:
        raise QgsProcessingException(f"the dataset '{metadata.name()}' has {count} time steps; choose one from 0 to "
                                     f"{count - 1}, or -1 for the last")
    vertices = layer.dataProvider().vertexCount()
    block = layer.datasetValues(QgsMeshDatasetIndex(group, index), 0, vertices)
    return np.asarray(block.values(), dtype=np.float64)[:vertices]
