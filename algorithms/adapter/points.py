"""Depth nodes from a point layer: one pass through QGIS's features, or whole columns through
OGR for a file, to arrays in the CRS the mesh is made in."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np
import shapely
from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsFeatureRequest,
    QgsProcessingException,
    QgsProcessingFeatureSource,
)

from ...core import crs as core_crs
from .. import compat
from .crs import choose_target_crs, crs_for_core
from .feedback import CHECK_EVERY, check_cancelled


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


def is_null(value) -> bool:
    is_null = getattr(value, "isNull", None)
    return bool(is_null()) if callable(is_null) else False


def read_points(source: QgsProcessingFeatureSource, index: int, feedback) -> PointSet:
    """Every point of ``source`` in its own CRS, in one pass through QGIS's features; depth from
    field ``index`` (or the geometry's Z for -1). Works for every provider."""
    request = QgsFeatureRequest()
    if index >= 0:
        request.setSubsetOfAttributes([index])
    else:
        request.setNoAttributes()
    total = max(source.featureCount(), 1)
    rows: List[Tuple[float, float, float]] = []
    fids: List[int] = []
    empty: List[int] = []
    for number, feature in enumerate(source.getFeatures(request)):
        if number % CHECK_EVERY == 0:
            check_cancelled(feedback)
            feedback.setProgress(100.0 * number / total)
        points = _points_of(feature.geometry())
        if not points:
            empty.append(feature.id())
            continue
        if index >= 0:
            value = feature.attribute(index)
            try:
                depth = float(value) if value is not None and not is_null(value) else math.nan
            except (TypeError, ValueError):
                depth = math.nan
            points = [(x, y, depth) for x, y, _ in points]
        rows.extend(points)
        fids.extend([feature.id()] * len(points))
    xyz = np.asarray(rows, dtype=np.float64).reshape(-1, 3)
    return PointSet(xyz=xyz, fids=np.asarray(fids, dtype=np.int64), crs=source.sourceCrs(), empty_fids=empty)


def ogr_location(alg, parameters, name: str, context) -> Optional[Tuple[str, Optional[str], Optional[int]]]:
    """``(path, layer name, layer index)`` when parameter ``name`` is a whole layer of a file that
    GDAL/OGR reads (GeoPackage, shapefile, FlatGeobuf...), so that its columns can be read in
    bulk; None for other providers, a selection, a feature limit, a filter or a subset string."""
    from qgis.core import QgsProcessingFeatureSourceDefinition, QgsProviderRegistry

    value = parameters.get(name)  # the raw value: only it tells whether a selection or limit applies
    if isinstance(value, QgsProcessingFeatureSourceDefinition) and (
            value.selectedFeaturesOnly or value.featureLimit >= 0 or getattr(value, "filterExpression", "")):
        return None
    layer = alg.parameterAsVectorLayer(parameters, name, context)
    if layer is None or layer.providerType() != "ogr" or layer.subsetString():
        return None
    parts = QgsProviderRegistry.instance().decodeUri("ogr", layer.source())
    path = parts.get("path")
    if not path:
        return None
    return path, parts.get("layerName") or None, parts.get("layerId")


def read_points_ogr(location, field: Optional[str], crs: QgsCoordinateReferenceSystem, feedback) -> Optional[PointSet]:
    """The same as :func:`read_points` for a file layer, read by OGR as whole columns (GDAL's
    Arrow stream as numpy: ten times faster on big files); None where that is not possible
    (no GDAL 3.6 bindings, a layer OGR reads otherwise), and the caller reads feature by feature."""
    try:
        from osgeo import gdal, ogr  # noqa: F401 (ogr registers the vector drivers)
    except ImportError:
        return None
    path, layer_name, layer_id = location
    try:
        dataset = gdal.OpenEx(path, gdal.OF_VECTOR | gdal.OF_READONLY)
        if dataset is None:
            return None
        layer = dataset.GetLayerByName(layer_name) if layer_name else dataset.GetLayer(int(layer_id or 0))
        if layer is None or not hasattr(layer, "GetArrowStreamAsNumPy"):
            return None
        definition = layer.GetLayerDefn()
        names = [definition.GetFieldDefn(i).GetName() for i in range(definition.GetFieldCount())]
        if field is not None and field not in names:
            return None
        layer.SetIgnoredFields([other for other in names if other != field])
        fid_name = layer.GetFIDColumn() or "OGC_FID"
        geometry_name = layer.GetGeometryColumn() or "wkb_geometry"
        xyz_parts, fid_parts, empty_parts = [], [], []
        for batch in layer.GetArrowStreamAsNumPy(options=["INCLUDE_FID=YES", "USE_MASKED_ARRAYS=YES"]):
            check_cancelled(feedback)
            if fid_name not in batch or geometry_name not in batch:
                return None
            fids = np.asarray(batch[fid_name], dtype=np.int64)
            blobs = np.array(np.ma.getdata(batch[geometry_name]), dtype=object)
            blobs[np.ma.getmaskarray(batch[geometry_name])] = None  # NULL geometries
            geometries = shapely.from_wkb(blobs)
            coords, owner = shapely.get_coordinates(geometries, include_z=True, return_index=True)
            finite = np.isfinite(coords[:, :2]).all(axis=1)
            coords, owner = coords[finite], owner[finite]
            if field is not None:
                values = np.ma.filled(np.ma.asarray(batch[field], dtype=np.float64), np.nan)
                coords[:, 2] = values[owner]
            has_point = np.zeros(fids.size, dtype=bool)
            has_point[owner] = True
            xyz_parts.append(coords)
            fid_parts.append(fids[owner])
            empty_parts.append(fids[~has_point])
    except (RuntimeError, ValueError, TypeError, shapely.errors.GEOSException):
        return None
    if not xyz_parts:
        return PointSet(xyz=np.zeros((0, 3)), fids=np.zeros(0, np.int64), crs=crs)
    return PointSet(xyz=np.vstack(xyz_parts), fids=np.concatenate(fid_parts), crs=crs,
                    empty_fids=np.concatenate(empty_parts).tolist())


def read_scatter(alg, parameters, context, feedback) -> PointSet:
    """The depth nodes of ``alg``'s INPUT, Z_FIELD and TARGET_CRS: check the layer, read it once
    (whole columns through OGR where it is a file, else feature by feature), choose the CRS and
    transform the arrays to it. The start of every algorithm that reads depth nodes."""
    source = alg.parameterAsSource(parameters, alg.INPUT, context)
    z_field = alg.parameterAsString(parameters, alg.Z_FIELD, context)
    requested = alg.parameterAsCrs(parameters, alg.TARGET_CRS, context)
    check_point_source(source)
    index = depth_field_index(source, z_field)
    location = ogr_location(alg, parameters, alg.INPUT, context)
    points = None if location is None else read_points_ogr(location, z_field or None, source.sourceCrs(), feedback)
    how = " (whole columns through OGR)" if points is not None else ""
    if points is None:
        points = read_points(source, index, feedback)
    if points.xyz.shape[0] < 3:
        missing = f" ({len(points.empty_fids)} features have none: null, empty or non-finite)" if points.empty_fids else ""
        raise QgsProcessingException(
            f"the input layer has {'no' if points.xyz.shape[0] == 0 else 'only ' + str(points.xyz.shape[0])} "
            f"usable point(s){missing}; a mesh needs at least three depth points"
        )
    target = choose_target_crs(points.crs, points.xyz[:, :2], requested, feedback)
    if target != points.crs:
        xy = core_crs.transform_xy(points.xyz[:, :2], crs_for_core(points.crs), crs_for_core(target))
        points.xyz = np.column_stack([xy, points.xyz[:, 2]])
    points.crs = target
    feedback.pushInfo(
        f"read {points.xyz.shape[0]} nodes in {target.authid()}"
        + how
        + (f"; {len(points.empty_fids)} features without a point are reported as dropped" if points.empty_fids else "")
    )
    return points
