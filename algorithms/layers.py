"""The one adapter between QGIS and the core: point layers to arrays, arrays to feature sinks,
and the feedback bridge. Nothing else in the plugin converts between the two worlds."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import numpy as np
import shapely
from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsFeature,
    QgsFeatureRequest,
    QgsField,
    QgsFields,
    QgsGeometry,
    QgsProcessingException,
    QgsProcessingFeatureSource,
    QgsProcessingMultiStepFeedback,
)

from ..core import crs as core_crs
from ..core.progress import Progress
from ..core.scatter import NO_GEOMETRY
from . import compat

WGS84 = "EPSG:4326"
SINK_BATCH = 20000


# --- feedback --------------------------------------------------------------------------------

def multi_step(count: int, feedback):
    """``QgsProcessingMultiStepFeedback`` that also honours a cancel made before it existed."""
    steps = QgsProcessingMultiStepFeedback(count, feedback)
    if feedback.isCanceled():
        steps.cancel()
    return steps


def core_progress(feedback) -> Progress:
    """A core :class:`Progress` that drives ``feedback`` (progress bar, log lines, cancel)."""

    def on_progress(fraction, message):
        if fraction is not None:
            feedback.setProgress(100.0 * fraction)
        if message:
            feedback.pushInfo(message)

    return Progress(on_progress, feedback.isCanceled)


# --- reading points --------------------------------------------------------------------------

@dataclass
class PointSet:
    """Nodes read from a point layer: ``xyz (n, 3)`` in ``crs``, ``fids (n,)`` of the features
    they came from (a multipoint gives several nodes), and the features that had no point."""

    xyz: np.ndarray
    fids: np.ndarray
    crs: QgsCoordinateReferenceSystem
    empty_fids: List[int] = field(default_factory=list)


def _points_of(geometry) -> List[Tuple[float, float, float]]:
    """(x, y, z) of every point of a point or multipoint geometry (z NaN where absent)."""
    if geometry is None or geometry.isNull() or geometry.isEmpty():
        return []
    shape = geometry.constGet()
    count = shape.numGeometries() if hasattr(shape, "numGeometries") else 1
    parts = [shape.geometryN(i) for i in range(count)] if hasattr(shape, "geometryN") else [shape]
    out = []
    for part in parts:
        if part is None or part.isEmpty() or not (math.isfinite(part.x()) and math.isfinite(part.y())):
            continue
        out.append((part.x(), part.y(), part.z() if part.is3D() else math.nan))
    return out


def check_point_source(source: Optional[QgsProcessingFeatureSource], name: str = "INPUT") -> None:
    if source is None:
        raise QgsProcessingException(f"the {name} layer could not be opened; choose a point layer")
    if source.featureCount() == 0:
        raise QgsProcessingException(f"the {name} layer has no points; give a layer with at least three depth points")
    if not compat.is_point_type(source.wkbType()):
        raise QgsProcessingException(
            f"the {name} layer is not a point layer; AutoMesh needs the depth nodes as points "
            "(use 'Extract vertices' to turn lines or polygons into points)"
        )


def depth_field_index(source: QgsProcessingFeatureSource, z_field: str) -> int:
    """Index of ``z_field`` in ``source``, or -1 to read Z from the geometry; raises when neither."""
    if z_field:
        index = source.fields().lookupField(z_field)
        if index < 0:
            raise QgsProcessingException(
                f"the depth field {z_field!r} is not in the input layer; choose one of its numeric fields")
        if not source.fields().at(index).isNumeric():
            raise QgsProcessingException(
                f"the depth field {z_field!r} is not numeric ({source.fields().at(index).typeName()}); "
                "choose a numeric field, or convert it with the field calculator"
            )
        return index
    if not compat.has_z(source.wkbType()):
        raise QgsProcessingException(
            "the input points have no Z value and no depth field was chosen; set Z_FIELD to the "
            "field that holds the depths, or give the points Z values"
        )
    return -1


def read_points(source: QgsProcessingFeatureSource, z_field: str, target: QgsCoordinateReferenceSystem,
                context, feedback) -> PointSet:
    """Every point of ``source`` in ``target``; depth from ``z_field`` or the geometry's Z."""
    index = depth_field_index(source, z_field)
    request = QgsFeatureRequest()
    request.setDestinationCrs(target, context.transformContext())
    if index >= 0:
        request.setSubsetOfAttributes([index])
    else:
        request.setNoAttributes()
    total = max(source.featureCount(), 1)
    rows: List[Tuple[float, float, float]] = []
    fids: List[int] = []
    empty: List[int] = []
    for number, feature in enumerate(source.getFeatures(request)):
        if number % 10000 == 0:
            if feedback.isCanceled():
                raise QgsProcessingException("the run was cancelled; nothing was written")
            feedback.setProgress(100.0 * number / total)
        points = _points_of(feature.geometry())
        if not points:
            empty.append(feature.id())
            continue
        if index >= 0:
            value = feature.attribute(index)
            try:
                depth = float(value) if value is not None and not _is_null(value) else math.nan
            except (TypeError, ValueError):
                depth = math.nan
            points = [(x, y, depth) for x, y, _ in points]
        rows.extend(points)
        fids.extend([feature.id()] * len(points))
    xyz = np.asarray(rows, dtype=np.float64).reshape(-1, 3)
    return PointSet(xyz=xyz, fids=np.asarray(fids, dtype=np.int64), crs=target, empty_fids=empty)


def _is_null(value) -> bool:
    is_null = getattr(value, "isNull", None)
    return bool(is_null()) if callable(is_null) else False


# --- the target CRS ----------------------------------------------------------------------------

def _is_metres(crs: QgsCoordinateReferenceSystem) -> bool:
    return not crs.isGeographic() and crs.mapUnits() == compat.METRES


def choose_target_crs(source: QgsProcessingFeatureSource, requested: QgsCoordinateReferenceSystem,
                      context, feedback) -> QgsCoordinateReferenceSystem:
    """The CRS to mesh in: ``requested`` when valid (and not in degrees); else the input CRS when
    it is projected in metres; else the WGS 84 UTM zone that pyproj picks for the points."""
    if requested is not None and requested.isValid():
        if requested.isGeographic():
            raise QgsProcessingException(
                f"TARGET_CRS {requested.authid() or requested.description()} is in degrees; a mesh is "
                "made in a projected CRS in metres: choose one (e.g. the local UTM zone) or leave "
                "TARGET_CRS empty to let AutoMesh pick the UTM zone"
            )
        return requested
    source_crs = source.sourceCrs()
    if not source_crs.isValid():
        raise QgsProcessingException(
            "the input layer has no CRS; set it in the layer's properties (Source > Assigned "
            "Coordinate Reference System) or give TARGET_CRS"
        )
    if _is_metres(source_crs):
        return source_crs
    lonlat = read_lonlat(source, context, feedback)
    if lonlat.shape[0] == 0:
        raise QgsProcessingException("the input layer has no points; give a layer with at least three depth points")
    if (np.abs(lonlat[:, 0]) > 180).any() or (np.abs(lonlat[:, 1]) > 90).any():
        raise QgsProcessingException(
            f"the input layer's CRS is {source_crs.authid() or source_crs.description()}, but its coordinates "
            "are not longitudes and latitudes (they reach "
            f"{float(np.abs(lonlat).max()):.6g}); set the layer's real CRS in its properties")
    try:
        authid = core_crs.utm_crs_for_lonlat(lonlat[:, 0], lonlat[:, 1])
    except ValueError as error:
        raise QgsProcessingException(str(error)) from None
    target = QgsCoordinateReferenceSystem(authid)
    feedback.pushInfo(
        f"input CRS {source_crs.authid() or source_crs.description()} is not projected in metres; "
        f"meshing in {authid} ({target.description()})"
    )
    return target


def read_lonlat(source: QgsProcessingFeatureSource, context, feedback) -> np.ndarray:
    """``(n, 2)`` longitude/latitude of every point, for choosing a UTM zone."""
    request = QgsFeatureRequest()
    request.setNoAttributes()
    wgs84 = QgsCoordinateReferenceSystem(WGS84)
    if source.sourceCrs() != wgs84:
        request.setDestinationCrs(wgs84, context.transformContext())
    coords: List[Tuple[float, float]] = []
    for number, feature in enumerate(source.getFeatures(request)):
        if number % 10000 == 0 and feedback.isCanceled():
            raise QgsProcessingException("the run was cancelled; nothing was written")
        coords.extend((x, y) for x, y, _ in _points_of(feature.geometry()))
    lonlat = np.asarray(coords, dtype=np.float64).reshape(-1, 2)
    return lonlat[np.isfinite(lonlat).all(axis=1)]


def read_scatter(source, z_field: str, requested_crs, context, feedback) -> PointSet:
    """Check the layer, choose the CRS, read the nodes: the start of every algorithm."""
    check_point_source(source)
    depth_field_index(source, z_field)
    target = choose_target_crs(source, requested_crs, context, feedback)
    points = read_points(source, z_field, target, context, feedback)
    if points.xyz.shape[0] < 3:
        missing = f" ({len(points.empty_fids)} features have none: null, empty or non-finite)" if points.empty_fids else ""
        raise QgsProcessingException(
            f"the input layer has {'no' if points.xyz.shape[0] == 0 else 'only ' + str(points.xyz.shape[0])} "
            f"usable point(s){missing}; a mesh needs at least three depth points"
        )
    feedback.pushInfo(
        f"read {points.xyz.shape[0]} nodes in {target.authid()}"
        + (f"; {len(points.empty_fids)} features without a point are reported as dropped" if points.empty_fids else "")
    )
    return points


def read_polygons(source, target: QgsCoordinateReferenceSystem, context):
    """The union of a polygon layer's features as one shapely geometry in ``target``."""
    if source is None:
        raise QgsProcessingException("the boundary layer could not be opened; choose a polygon layer")
    request = QgsFeatureRequest()
    request.setNoAttributes()
    request.setDestinationCrs(target, context.transformContext())
    parts = []
    for feature in source.getFeatures(request):
        geometry = feature.geometry()
        if geometry is None or geometry.isNull() or geometry.isEmpty():
            continue
        parts.append(shapely.from_wkb(bytes(geometry.asWkb())))
    polygons = [p for p in parts if p.geom_type in ("Polygon", "MultiPolygon")]
    if not polygons:
        raise QgsProcessingException("the boundary layer has no polygon; draw or choose a polygon round the nodes")
    merged = shapely.union_all(shapely.force_2d(np.asarray(polygons, dtype=object)))
    return merged


# --- writing ---------------------------------------------------------------------------------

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
NODE_FIELDS = (("node_id", compat.FIELD_LONG), ("z", compat.FIELD_DOUBLE))


def _add_all(sink, features: List[QgsFeature], name: str) -> None:
    if not sink.addFeatures(features, compat.FAST_INSERT):
        message = sink.lastError() if hasattr(sink, "lastError") else ""
        raise QgsProcessingException(f"could not write to the {name} output {message}".strip())


def polygon_z_wkb(rings_xyz: Sequence[np.ndarray]) -> bytes:
    """ISO WKB of a PolygonZ from closed rings of ``(k, 3)`` coordinates."""
    import struct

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


def write_boundary(sink, polygon, xyz: np.ndarray, name: str = "boundary") -> int:
    """One PolygonZ feature per part of ``polygon`` (vertices at nodes; z from ``xyz (n, 3)``)."""
    lookup = {(float(x), float(y)): float(z) for x, y, z in xyz}
    parts = list(getattr(polygon, "geoms", [polygon]))
    features = []
    for number, part in enumerate(parts, start=1):
        rings = [part.exterior, *part.interiors]
        rings_xyz = []
        for ring in rings:
            coords = np.asarray(ring.coords)[:, :2]
            z = np.array([lookup.get((float(x), float(y)), math.nan) for x, y in coords])
            rings_xyz.append(np.column_stack([coords, z]))
        feature = QgsFeature()
        feature.setGeometry(_geometry_from_wkb(polygon_z_wkb(rings_xyz)))
        feature.setAttributes([number, int(len(part.exterior.coords) - 1), len(part.interiors),
                               float(part.area), float(part.length)])
        features.append(feature)
    _add_all(sink, features, name)
    return len(features)


def write_triangles(sink, nodes: np.ndarray, triangles: np.ndarray, node_ids: np.ndarray,
                    element_ids: np.ndarray, materials: np.ndarray, quality: dict, feedback,
                    name: str = "mesh") -> int:
    """One PolygonZ triangle per element with its ids (AdH numbering), material and quality."""
    count = triangles.shape[0]
    corners = nodes[triangles[:, [0, 1, 2, 0]]]  # (m, 4, 3): closed ring
    header = np.frombuffer(
        np.array([1], "<u1").tobytes() + np.array([1003, 1, 4], "<u4").tobytes(), dtype=np.uint8
    )
    ring_bytes = np.ascontiguousarray(corners, dtype="<f8").view(np.uint8).reshape(count, -1)
    blob = np.hstack([np.broadcast_to(header, (count, header.size)), ring_bytes])
    ids = node_ids[triangles]
    area, angle, aspect = quality["area"], quality["min_angle"], quality["aspect_ratio"]
    for start in range(0, count, SINK_BATCH):
        if feedback.isCanceled():
            raise QgsProcessingException("the run was cancelled; the outputs are incomplete")
        stop = min(start + SINK_BATCH, count)
        features = []
        for k in range(start, stop):
            feature = QgsFeature()
            feature.setGeometry(_geometry_from_wkb(blob[k].tobytes()))
            feature.setAttributes([int(element_ids[k]), int(ids[k, 0]), int(ids[k, 1]), int(ids[k, 2]),
                                   int(materials[k]), float(area[k]), float(angle[k]), float(aspect[k])])
            features.append(feature)
        _add_all(sink, features, name)
        feedback.setProgress(100.0 * stop / max(count, 1))
    return count


def write_points(sink, xyz: np.ndarray, attributes: Sequence[list], name: str) -> int:
    """One PointZ per row of ``xyz`` (rows with NaN x or y get no geometry)."""
    features = []
    for (x, y, z), attrs in zip(xyz.tolist(), attributes):
        feature = QgsFeature()
        if math.isfinite(x) and math.isfinite(y):
            feature.setGeometry(_geometry_from_wkb(
                np.array([1], "<u1").tobytes() + np.array([1001], "<u4").tobytes()
                + np.array([x, y, z], "<f8").tobytes()))
        feature.setAttributes(list(attrs))
        features.append(feature)
        if len(features) >= SINK_BATCH:
            _add_all(sink, features, name)
            features = []
    _add_all(sink, features, name)
    return len(attributes)


def dropped_rows(points: PointSet, dropped: np.ndarray, reasons: Sequence[str]):
    """``(xyz, attribute rows)`` of the dropped-nodes output: the core's dropped nodes (with
    their 1-based input number) and the features that had no point at all."""
    xyz = points.xyz[dropped] if dropped.size else np.zeros((0, 3))
    rows = [[int(i) + 1, int(points.fids[i]), _finite_or_none(points.xyz[i, 2]), reason]
            for i, reason in zip(dropped.tolist(), reasons)]
    empty_xyz = np.full((len(points.empty_fids), 3), math.nan)
    rows += [[None, int(fid), None, NO_GEOMETRY] for fid in points.empty_fids]
    return np.vstack([xyz, empty_xyz]), rows


def _finite_or_none(value: float):
    return float(value) if math.isfinite(value) else None


def crs_for_core(crs: QgsCoordinateReferenceSystem) -> str:
    """An authority id, or WKT2 where there is none, for the core (never ``authid().split``)."""
    return crs.authid() if crs.authid() else crs.toWkt(compat.WKT2)
