"""A core Mesh (and a route) to QGIS feature sinks: the boundary, the triangles, the nodes, the
dropped points; a plain GeoPackage path is written in bulk (:mod:`.gpkg`)."""

from __future__ import annotations

import math
import struct
from typing import List, Sequence, Tuple

import numpy as np
import shapely
from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsFeature,
    QgsField,
    QgsFields,
    QgsGeometry,
    QgsProcessingException,
)

from ...core.bulk import collector_paused
from ...core.mesh import DEPTH_SOURCE_NAMES, Mesh
from ...core.scatter import NO_GEOMETRY
from .. import compat
from .crs import crs_for_core
from .feedback import SINK_BATCH, check_cancelled
from .gpkg import gpkg_destination, load_on_completion, write_gpkg
from .points import PointSet

ROUTE_FIELDS = (("length", compat.FIELD_DOUBLE), ("min_depth", compat.FIELD_DOUBLE), ("draft", compat.FIELD_DOUBLE),
                ("under_keel", compat.FIELD_DOUBLE), ("controlling_depth", compat.FIELD_DOUBLE))


def write_route(sink, route, draft: float, under_keel: float) -> None:
    """The route as one LineString feature with its length, smallest depth and the vessel."""
    feature = QgsFeature()
    coordinates = np.ascontiguousarray(route.path, dtype="<f8")
    feature.setGeometry(_geometry_from_wkb(struct.pack("<BII", 1, 2, coordinates.shape[0]) + coordinates.tobytes()))
    feature.setAttributes([route.length, route.min_depth, float(draft), float(under_keel), route.controlling_depth])
    _add_all(sink, [feature], "route")


def fields_of(spec: Sequence[Tuple[str, object]]) -> QgsFields:
    fields = QgsFields()
    for name, kind in spec:
        fields.append(QgsField(name, kind))
    return fields


BOUNDARY_FIELDS = (("part", compat.FIELD_INT), ("nodes", compat.FIELD_INT), ("holes", compat.FIELD_INT),
                   ("area", compat.FIELD_DOUBLE), ("perimeter", compat.FIELD_DOUBLE))


MESH_FIELDS = (("element_id", compat.FIELD_LONG), ("n1", compat.FIELD_LONG), ("n2", compat.FIELD_LONG),
               ("n3", compat.FIELD_LONG), ("material", compat.FIELD_INT), ("area", compat.FIELD_DOUBLE),
               ("min_angle", compat.FIELD_DOUBLE), ("aspect_ratio", compat.FIELD_DOUBLE))


DROPPED_FIELDS = (("node_id", compat.FIELD_LONG), ("fid", compat.FIELD_LONG), ("z", compat.FIELD_DOUBLE),
                  ("reason", compat.FIELD_STRING))


NODE_FIELDS = (("node_id", compat.FIELD_LONG), ("input_row", compat.FIELD_LONG), ("z", compat.FIELD_DOUBLE),
               ("depth_source", compat.FIELD_STRING), ("data_distance", compat.FIELD_DOUBLE))


def _add_all(sink, features: List[QgsFeature], name: str) -> None:
    if not sink.addFeatures(features, compat.FAST_INSERT):
        message = sink.lastError() if hasattr(sink, "lastError") else ""
        raise QgsProcessingException(f"could not write to the {name} output {message}".strip())


def polygon_z_wkb(rings_xyz: Sequence[np.ndarray]) -> bytes:
    """ISO WKB of a PolygonZ from closed rings of ``(k, 3)`` coordinates."""
    chunks = [struct.pack("<BII", 1, 1003, len(rings_xyz))]
    for ring in rings_xyz:
        ring = np.asarray(ring, dtype="<f8")
        chunks.append(struct.pack("<I", ring.shape[0]))
        chunks.append(ring.tobytes())
    return b"".join(chunks)


def _geometry_from_wkb(wkb: bytes) -> QgsGeometry:
    geometry = QgsGeometry()
    geometry.fromWkb(wkb)
    return geometry


def _ring_xyz(ring) -> np.ndarray:
    """``(k, 3)`` coordinates of a shapely ring, z NaN where it has none."""
    coords = shapely.get_coordinates(ring, include_z=True)
    return coords if coords.shape[1] == 3 else np.column_stack([coords, np.full(coords.shape[0], math.nan)])


def write_boundary(sink, polygon, name: str = "boundary") -> int:
    """One PolygonZ feature per part of ``polygon`` (vertices at nodes, with their z)."""
    features = []
    for number, part in enumerate(getattr(polygon, "geoms", [polygon]), start=1):
        feature = QgsFeature()
        feature.setGeometry(_geometry_from_wkb(polygon_z_wkb([_ring_xyz(r) for r in (part.exterior, *part.interiors)])))
        feature.setAttributes([number, int(len(part.exterior.coords) - 1), len(part.interiors),
                               float(part.area), float(part.length)])
        features.append(feature)
    _add_all(sink, features, name)
    return len(features)


def _triangle_rows(mesh: Mesh, start: int, stop: int) -> Tuple[np.ndarray, np.ndarray, List[list]]:
    """``(wkb (k, 109) uint8, envelope (k, 4), columns)`` of elements ``start:stop``: the ISO WKB
    PolygonZ of each (a closed ring of its three corners), its min x, max x, min y, max y, and
    the attribute columns of MESH_FIELDS as lists."""
    triangles = mesh.triangles[start:stop]
    count = triangles.shape[0]
    header = np.frombuffer(struct.pack("<BIII", 1, 1003, 1, 4), dtype=np.uint8)
    corners = np.ascontiguousarray(mesh.nodes[triangles[:, [0, 1, 2, 0]]], dtype="<f8")  # (k, 4, 3)
    wkb = np.hstack([np.broadcast_to(header, (count, header.size)), corners.view(np.uint8).reshape(count, -1)])
    x, y = corners[:, :3, 0], corners[:, :3, 1]
    envelope = np.column_stack([x.min(axis=1), x.max(axis=1), y.min(axis=1), y.max(axis=1)])
    quality = mesh.quality
    columns = [list(range(start + 1, stop + 1)), *(triangles + 1).T.tolist(), mesh.materials[start:stop].tolist(),
               *(quality[key][start:stop].tolist() for key in ("area", "min_angle", "aspect_ratio"))]
    return wkb, envelope, columns


def write_triangles(sink, mesh: Mesh, feedback, name: str = "mesh") -> int:
    """One PolygonZ triangle per element of ``mesh`` into ``sink``, with its AdH ids, material
    and quality (MESH_FIELDS)."""
    count = mesh.triangles.shape[0]
    with collector_paused():
        for start in range(0, count, SINK_BATCH):
            check_cancelled(feedback)
            stop = min(start + SINK_BATCH, count)
            wkb, _, columns = _triangle_rows(mesh, start, stop)
            features = []
            for k in range(stop - start):
                feature = QgsFeature()
                feature.setGeometry(_geometry_from_wkb(wkb[k].tobytes()))
                feature.setAttributes([column[k] for column in columns])
                features.append(feature)
            _add_all(sink, features, name)
            feedback.setProgress(100.0 * stop / max(count, 1))
    return count


def triangle_output(alg, parameters, name: str, context, mesh: Mesh, crs: QgsCoordinateReferenceSystem,
                    feedback) -> str:
    """Write output ``name`` (a triangle layer of MESH_FIELDS) from ``mesh``; its destination id.
    A plain ``.gpkg`` path is written in bulk, anything else through QGIS's feature sink."""
    path = gpkg_destination(parameters, name)
    if path is None:
        sink, destination = alg.sink(parameters, name, context, fields_of(MESH_FIELDS), compat.WKB_POLYGON_Z, crs)
        write_triangles(sink, mesh, feedback)
        return destination
    from osgeo import ogr

    write_gpkg(path, MESH_FIELDS, ogr.wkbPolygon25D, crs_for_core(crs) if crs.isValid() else None,
               mesh.triangles.shape[0], lambda start, stop: _triangle_rows(mesh, start, stop), feedback, "elements")
    load_on_completion(alg, parameters, name, path, context)
    return path


def _write_points(sink, xyz: np.ndarray, attributes: Sequence[list], name: str) -> int:
    """One PointZ per row of ``xyz`` (rows with NaN x or y get no geometry)."""
    features = []
    for (x, y, z), attrs in zip(xyz.tolist(), attributes):
        feature = QgsFeature()
        if math.isfinite(x) and math.isfinite(y):
            feature.setGeometry(_geometry_from_wkb(struct.pack("<BIddd", 1, 1001, x, y, z)))
        feature.setAttributes(list(attrs))
        features.append(feature)
        if len(features) >= SINK_BATCH:
            _add_all(sink, features, name)
            features = []
    _add_all(sink, features, name)
    return len(attributes)


FILE_NODE_FIELDS = NODE_FIELDS[:3]  # the nodes of a mesh read from a file: where its z came from is not known


def write_nodes(sink, mesh: Mesh, name: str = "nodes", sources: bool = True) -> int:
    """One PointZ per node of ``mesh`` with its AdH id, the 1-based input row it came from (NULL
    for a node the mesher made), z and (``sources``: NODE_FIELDS, else FILE_NODE_FIELDS) where z
    came from and how far the nearest data is: the map between AdH ids and input rows, both
    ways, and how far each depth can be trusted."""
    source, distance = mesh.sources()
    rows = [[i, row + 1 if row >= 0 else None, z, DEPTH_SOURCE_NAMES[k], _finite_or_none(d)] for i, row, z, k, d in
            zip(range(1, mesh.nodes.shape[0] + 1), mesh.node_rows.tolist(), mesh.nodes[:, 2].tolist(),
                source.tolist(), distance.tolist())]
    if not sources:
        rows = [row[:3] for row in rows]
    return _write_points(sink, mesh.nodes, rows, name)


def write_dropped(sink, mesh: Mesh, points: PointSet, name: str = "dropped nodes") -> int:
    """The dropped-nodes output: every input point in no element of ``mesh`` (node_id is its
    1-based input number) with its reason, and the features of ``points`` that had no point."""
    rows = [[row + 1, int(points.fids[row]), _finite_or_none(z), reason]
            for row, z, reason in zip(mesh.dropped_rows.tolist(), mesh.dropped_xyz[:, 2].tolist(), mesh.dropped_reasons)]
    rows += [[None, int(fid), None, NO_GEOMETRY] for fid in points.empty_fids]
    xyz = np.vstack([mesh.dropped_xyz, np.full((len(points.empty_fids), 3), math.nan)])
    return _write_points(sink, xyz, rows, name)


def dropped_count(mesh: Mesh, points: PointSet) -> int:
    """Input points in no element: the core's dropped nodes and the features without a point."""
    return int(mesh.dropped_rows.size + len(points.empty_fids))


def _finite_or_none(value: float):
    return float(value) if math.isfinite(value) else None
