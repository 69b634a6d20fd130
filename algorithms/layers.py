"""The one adapter between QGIS and the core: layers to arrays, a core Mesh to feature sinks, CRS
objects to the core's CRS strings, and the feedback bridge. Nothing else in the plugin converts
between the two worlds."""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from pathlib import Path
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
from ..core import open_boundaries
from ..core.bulk import collector_paused
from ..core.mesh import Mesh
from ..core.progress import Cancelled, Progress
from ..core.scatter import NO_GEOMETRY
from . import compat

WGS84 = "EPSG:4326"
SINK_BATCH = 20000
CHECK_EVERY = 10000  # features between two looks at the cancel button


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


def check_cancelled(feedback) -> None:
    """Raise the core's :class:`Cancelled` (reported by the base class) once the user cancels."""
    if feedback.isCanceled():
        raise Cancelled()


# --- CRS -------------------------------------------------------------------------------------

def crs_for_core(crs: QgsCoordinateReferenceSystem) -> str:
    """An authority id, or WKT2 where there is none, for the core (never ``authid().split``)."""
    return crs.authid() if crs.authid() else crs.toWkt(compat.WKT2)


def qgis_crs(text: Optional[str]) -> QgsCoordinateReferenceSystem:
    """The QGIS CRS of a core CRS string (authority id or WKT); an invalid CRS for None."""
    if not text:
        return QgsCoordinateReferenceSystem()
    crs = QgsCoordinateReferenceSystem(text)
    return crs if crs.isValid() else QgsCoordinateReferenceSystem.fromWkt(text)


def _is_metres(crs: QgsCoordinateReferenceSystem) -> bool:
    return not crs.isGeographic() and crs.mapUnits() == compat.METRES


def _describe(crs: QgsCoordinateReferenceSystem) -> str:
    return crs.authid() or crs.description()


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


def _is_null(value) -> bool:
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
                depth = float(value) if value is not None and not _is_null(value) else math.nan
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


def choose_target_crs(points: PointSet, requested: QgsCoordinateReferenceSystem,
                      feedback) -> QgsCoordinateReferenceSystem:
    """The CRS to mesh in: ``requested`` when valid (and not in degrees); else the points' CRS
    when it is projected in metres; else the WGS 84 UTM zone that pyproj picks for the points."""
    if requested is not None and requested.isValid():
        if requested.isGeographic():
            raise QgsProcessingException(
                f"TARGET_CRS {_describe(requested)} is in degrees; a mesh is made in a projected CRS in "
                "metres: choose one (e.g. the local UTM zone) or leave TARGET_CRS empty to let AutoMesh "
                "pick the UTM zone"
            )
        return requested
    source_crs = points.crs
    if not source_crs.isValid():
        raise QgsProcessingException(
            "the input layer has no CRS; set it in the layer's properties (Source > Assigned "
            "Coordinate Reference System) or give TARGET_CRS"
        )
    if _is_metres(source_crs):
        return source_crs
    if points.xyz.shape[0] == 0:
        raise QgsProcessingException("the input layer has no points; give a layer with at least three depth points")
    xy = points.xyz[:, :2]
    if source_crs.isGeographic() and ((np.abs(xy[:, 0]) > 360).any() or (np.abs(xy[:, 1]) > 90).any()):
        raise QgsProcessingException(
            f"the input layer's CRS is {_describe(source_crs)}, but its coordinates are not longitudes "
            f"and latitudes (they reach {float(np.abs(xy).max()):.6g}); set the layer's real CRS in its properties")
    lonlat = core_crs.transform_xy(xy, crs_for_core(source_crs), WGS84)
    lonlat = lonlat[np.isfinite(lonlat).all(axis=1)]
    if lonlat.shape[0] == 0 or (np.abs(lonlat[:, 1]) > 90).any():
        raise QgsProcessingException(
            f"the input layer's coordinates are not positions in its CRS {_describe(source_crs)}; "
            "set the layer's real CRS in its properties")
    try:
        authid = core_crs.utm_crs_for_lonlat(lonlat[:, 0], lonlat[:, 1])
    except ValueError as error:
        raise QgsProcessingException(str(error)) from None
    target = QgsCoordinateReferenceSystem(authid)
    feedback.pushInfo(
        f"input CRS {_describe(source_crs)} is not projected in metres; meshing in {authid} ({target.description()})"
    )
    return target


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
    target = choose_target_crs(points, requested, feedback)
    if points.xyz.shape[0] and target != points.crs:
        xy = core_crs.transform_xy(points.xyz[:, :2], crs_for_core(points.crs), crs_for_core(target))
        points.xyz = np.column_stack([xy, points.xyz[:, 2]])
    points.crs = target
    if points.xyz.shape[0] < 3:
        missing = f" ({len(points.empty_fids)} features have none: null, empty or non-finite)" if points.empty_fids else ""
        raise QgsProcessingException(
            f"the input layer has {'no' if points.xyz.shape[0] == 0 else 'only ' + str(points.xyz.shape[0])} "
            f"usable point(s){missing}; a mesh needs at least three depth points"
        )
    feedback.pushInfo(
        f"read {points.xyz.shape[0]} nodes in {target.authid()}"
        + how
        + (f"; {len(points.empty_fids)} features without a point are reported as dropped" if points.empty_fids else "")
    )
    return points


def _read_geometries(source, target: QgsCoordinateReferenceSystem, context) -> list:
    """The non-empty geometries of ``source`` in ``target``, as shapely geometries (with Z)."""
    request = QgsFeatureRequest()
    request.setNoAttributes()
    request.setDestinationCrs(target, context.transformContext())
    parts = []
    for feature in source.getFeatures(request):
        geometry = feature.geometry()
        if geometry is None or geometry.isNull() or geometry.isEmpty():
            continue
        parts.append(shapely.from_wkb(bytes(geometry.asWkb())))
    return parts


def read_polygons(source, target: QgsCoordinateReferenceSystem, context, name: str = "BOUNDARY"):
    """The union of a polygon layer's features as one shapely geometry in ``target``; a clear
    error for a layer of other geometries, with no polygon, or with invalid polygons."""
    if source is None:
        raise QgsProcessingException(f"the {name} layer could not be opened; choose a polygon layer")
    parts = _read_geometries(source, target, context)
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
    return shapely.union_all(parts)


def read_shoreline(alg, parameters, target: QgsCoordinateReferenceSystem, context):
    """The ``Shoreline`` of ``alg``'s optional WATER and LAND polygon layers, or None."""
    from ..core.shoreline import Shoreline

    layers = {}
    for name in (alg.WATER, alg.LAND):
        if parameters.get(name):
            layers[name] = read_polygons(alg.parameterAsSource(parameters, name, context), target, context, name)
    if not layers:
        return None
    try:
        return Shoreline(water=layers.get(alg.WATER), land=layers.get(alg.LAND))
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
            spec[key] = None if value is None or _is_null(value) else value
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
            materials.append(float(value) if value is not None and not _is_null(value) else math.nan)
        except (TypeError, ValueError):
            materials.append(math.nan)
    return (np.asarray(corners, dtype=np.float64).reshape(-1, 3, 3),
            np.asarray(ids, dtype=np.int64) if has_ids else None, np.asarray(materials, dtype=np.float64))


def read_mesh_layer(layer, crs: QgsCoordinateReferenceSystem, feedback) -> Mesh:
    """The :class:`Mesh` of a QGIS mesh layer, z its bed elevation: a 2DM/3DM file (what
    AutoMesh writes) through the core's reader, any other mesh through QGIS, its polygons split
    into triangles."""
    from qgis.core import QgsMesh, QgsProviderRegistry

    from ..core import adh
    from ..core.mesh import mesh_from_corners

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


ROUTE_FIELDS = (("length", compat.FIELD_DOUBLE), ("min_depth", compat.FIELD_DOUBLE), ("draft", compat.FIELD_DOUBLE),
                ("under_keel", compat.FIELD_DOUBLE), ("controlling_depth", compat.FIELD_DOUBLE))


def write_route(sink, route, draft: float, under_keel: float) -> None:
    """The route as one LineString feature with its length, smallest depth and the vessel."""
    feature = QgsFeature()
    coordinates = np.ascontiguousarray(route.path, dtype="<f8")
    feature.setGeometry(_geometry_from_wkb(struct.pack("<BII", 1, 2, coordinates.shape[0]) + coordinates.tobytes()))
    feature.setAttributes([route.length, route.min_depth, float(draft), float(under_keel), route.controlling_depth])
    _add_all(sink, [feature], "route")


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
NODE_FIELDS = (("node_id", compat.FIELD_LONG), ("input_row", compat.FIELD_LONG), ("z", compat.FIELD_DOUBLE))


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


# --- GeoPackage files written in bulk -------------------------------------------------------------

# A GeoPackage output gets GDAL's R-tree spatial index up to this many features; building it
# costs about 8 microseconds a feature (16 s for a 2M-element mesh), more than all the rest of
# the writing, and for big meshes the AdH mesh layer is the faster view anyway.
GPKG_INDEX_LIMIT = 250_000
GPKG_BATCH = 100_000
GPKG_ROWS_PER_STATEMENT = 64  # 64 rows of 9 values stay far below SQLite's 32,766 parameters


def gpkg_destination(parameters, name: str) -> Optional[str]:
    """The file path when output ``name`` is a new GeoPackage given as a plain ``.gpkg`` path
    (no layer name inside it, no appending), which :func:`write_gpkg` writes in bulk; else None
    and the output goes through QGIS's feature sink."""
    from qgis.core import QgsProcessingOutputLayerDefinition

    # The raw value, not parameterAsOutputLayer: that would also register a layer to load.
    value = parameters.get(name)
    if isinstance(value, QgsProcessingOutputLayerDefinition):
        if value.useRemapping() or value.sink.propertyType() != value.sink.StaticProperty:
            return None
        value = value.sink.staticValue()
    if not isinstance(value, str) or "|" in value or value.lower().startswith(("ogr:", "memory:")) \
            or not value.lower().endswith(".gpkg"):
        return None
    return value


def load_on_completion(alg, parameters, name: str, path: str, context) -> None:
    """Ask Processing to load the file written at ``path`` when the run ends, as it does for a
    sink, when the caller asked for it (the toolbox dialog's 'Open output file')."""
    from qgis.core import QgsProcessingContext, QgsProcessingOutputLayerDefinition, QgsProcessingUtils

    value = parameters.get(name)
    if not isinstance(value, QgsProcessingOutputLayerDefinition) or value.destinationProject is None:
        return
    label = value.destinationName or alg.parameterDefinition(name).description()
    hint = getattr(getattr(QgsProcessingUtils, "LayerHint", None), "Vector", None)
    details = QgsProcessingContext.LayerDetails(label, value.destinationProject, name, hint) if hint is not None \
        else QgsProcessingContext.LayerDetails(label, value.destinationProject, name)
    context.addLayerToLoadOnCompletion(path, details)


def write_gpkg(path: str, spec: Sequence[Tuple[str, object]], geometry_type: int, crs_text: Optional[str],
               count: int, rows, feedback, name: str) -> None:
    """A GeoPackage at ``path`` with one layer named after the file: fields ``spec`` (name, QGIS
    field type), OGR ``geometry_type`` and ``count`` features. ``rows(start, stop)`` gives those
    features as ``(wkb (k, w) uint8 ISO WKB, envelope (k, 4) min x, max x, min y, max y,
    attribute columns)``. GDAL makes the file, its tables and its CRS; the rows go in with bulk
    SQLite inserts (a QGIS sink converts each feature on its own, three times slower). Written
    to a temporary file in the same folder and renamed, so a failed run leaves no half file."""
    import os
    import sqlite3
    import tempfile
    from pathlib import Path

    from osgeo import gdal, ogr, osr

    target = Path(path)
    if not target.parent.is_dir():
        raise QgsProcessingException(f"cannot write {path}: the folder {target.parent} does not exist; "
                                     "create it or choose another path")
    table = target.stem
    handle, temporary = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=".gpkg", dir=target.parent)
    os.close(handle)
    os.unlink(temporary)
    kinds = ((compat.FIELD_LONG, ogr.OFTInteger64), (compat.FIELD_INT, ogr.OFTInteger),
             (compat.FIELD_DOUBLE, ogr.OFTReal), (compat.FIELD_STRING, ogr.OFTString))
    try:
        # GDAL's error mode is the process's (QGIS's): check results instead of switching it.
        dataset = ogr.GetDriverByName("GPKG").CreateDataSource(temporary, options=["ADD_GPKG_OGR_CONTENTS=NO"])
        srs = None
        if crs_text:
            srs = osr.SpatialReference()
            srs.SetFromUserInput(crs_text)
            srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
        layer = None if dataset is None else dataset.CreateLayer(
            table, srs, geometry_type, options=["SPATIAL_INDEX=NO", "GEOMETRY_NAME=geom", "FID=fid"])
        if layer is None:
            raise QgsProcessingException(f"cannot write {path}: {gdal.GetLastErrorMsg() or 'GDAL could not create it'}; "
                                         "choose a folder you can write to")
        for field_name, kind in spec:
            layer.CreateField(ogr.FieldDefn(field_name, next(v for k, v in kinds if k == kind)))
        layer = dataset = None  # closes the file
        database = sqlite3.connect(temporary)
        try:
            srs_id = database.execute("SELECT srs_id FROM gpkg_geometry_columns WHERE table_name = ?", (table,)).fetchone()[0]
            database.execute("PRAGMA synchronous = OFF")
            database.execute("PRAGMA journal_mode = MEMORY")
            with collector_paused():
                extent = _insert_rows(database, table, [field_name for field_name, _ in spec], srs_id, count, rows, feedback)
            if count:
                database.execute("UPDATE gpkg_contents SET min_x = ?, max_x = ?, min_y = ?, max_y = ? WHERE table_name = ?",
                                 (*(float(v) for v in extent), table))
            database.commit()
        finally:
            database.close()
        if count <= GPKG_INDEX_LIMIT:
            dataset = gdal.OpenEx(temporary, gdal.OF_VECTOR | gdal.OF_UPDATE)
            if dataset is not None:
                dataset.ReleaseResultSet(dataset.ExecuteSQL(f"SELECT CreateSpatialIndex('{table}', 'geom')"))
            dataset = None
        else:
            feedback.pushInfo(
                f"{target.name}: {count} {name} written without a spatial index (it would take about "
                f"{count * 8e-6:.0f} s); if you pan and zoom on it a lot, add one with Vector > Data "
                "Management Tools > Create Spatial Index")
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def _insert_rows(database, table: str, names: Sequence[str], srs_id: int, count: int, rows, feedback) -> List[float]:
    """Insert ``count`` features from ``rows(start, stop)`` (see :func:`write_gpkg`) into ``table``
    as GeoPackage blobs and attribute columns ``names``; their extent (min x, max x, min y, max y)."""
    # GeoPackageBinary header: 'GP', version 0, flags 3 (little endian, xy envelope), srs_id.
    header = np.frombuffer(b"GP\x00\x03" + struct.pack("<i", srs_id), dtype=np.uint8)
    per_row = len(names) + 1
    columns_sql = ", ".join(f'"{name}"' for name in names)
    row_marks = "(?" + ", ?" * len(names) + ")"

    def insert(row_count: int) -> str:
        return f'INSERT INTO "{table}" (geom, {columns_sql}) VALUES ' + ", ".join([row_marks] * row_count)

    # Several rows per statement: a third of the time of one row each.
    many, step = insert(GPKG_ROWS_PER_STATEMENT), GPKG_ROWS_PER_STATEMENT * per_row
    extent = [np.inf, -np.inf, np.inf, -np.inf]
    for start in range(0, count, GPKG_BATCH):
        check_cancelled(feedback)
        stop = min(start + GPKG_BATCH, count)
        wkb, envelope, columns = rows(start, stop)
        blob = np.hstack([np.broadcast_to(header, (stop - start, 8)),
                          np.ascontiguousarray(envelope, dtype="<f8").view(np.uint8).reshape(-1, 32), wkb])
        width, view = blob.shape[1], memoryview(blob.reshape(-1))
        values = [None] * ((stop - start) * per_row)  # row after row: blob, then the attributes
        values[0::per_row] = [view[k * width:(k + 1) * width] for k in range(stop - start)]
        for j, column in enumerate(columns, start=1):
            values[j::per_row] = column
        whole = len(values) // step * step
        database.executemany(many, (values[i:i + step] for i in range(0, whole, step)))
        if whole < len(values):
            database.execute(insert((len(values) - whole) // per_row), values[whole:])
        extent = [min(extent[0], envelope[:, 0].min()), max(extent[1], envelope[:, 1].max()),
                  min(extent[2], envelope[:, 2].min()), max(extent[3], envelope[:, 3].max())]
        feedback.setProgress(100.0 * stop / max(count, 1))
    return extent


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


def write_nodes(sink, mesh: Mesh, name: str = "nodes") -> int:
    """One PointZ per node of ``mesh`` with its AdH id, the 1-based input row it came from (NULL
    for a node the mesher made) and z: the map between AdH ids and input rows, both ways."""
    rows = [[i, row + 1 if row >= 0 else None, z] for i, row, z in
            zip(range(1, mesh.nodes.shape[0] + 1), mesh.node_rows.tolist(), mesh.nodes[:, 2].tolist())]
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


MAX_RASTER_CELLS = 250_000_000  # about 2 GB as float64, 10 GB by the end of a cell mesh


def read_raster(layer, band: int, feedback):
    """``(values (rows, cols) float64 with NaN for nodata, (x0, y0, dx, dy))`` of ``band`` of a
    raster layer, read whole through GDAL; a clear error for what cannot be meshed."""
    from osgeo import gdal

    if layer is None or not layer.isValid():
        raise QgsProcessingException("the INPUT raster could not be opened; choose a raster layer")
    source = layer.source()
    dataset = gdal.Open(source.split("|")[0]) if layer.providerType() == "gdal" else None
    if dataset is None:
        raise QgsProcessingException(f"the raster {layer.name()!r} is not a file GDAL can read (provider "
                                     f"{layer.providerType()}); save it as a GeoTIFF first (Export > Save As)")
    if not 1 <= band <= dataset.RasterCount:
        raise QgsProcessingException(f"BAND {band} does not exist; the raster has {dataset.RasterCount} band(s)")
    cells = dataset.RasterXSize * dataset.RasterYSize
    if cells > MAX_RASTER_CELLS:
        raise QgsProcessingException(
            f"the raster has {cells / 1e6:.0f} million cells (more than {MAX_RASTER_CELLS / 1e6:.0f} million, "
            f"{8 * cells / 2 ** 30:.0f} GB as numbers); clip it to the water you want ('Clip raster by extent') "
            "or resample it to larger cells ('Warp (reproject)' with a target resolution)")
    x0, dx, rx, y0, ry, dy = dataset.GetGeoTransform()
    if rx or ry or dy >= 0:
        raise QgsProcessingException("the raster is rotated or south-up; warp it north-up first ('Warp (reproject)')")
    raster_band = dataset.GetRasterBand(band)
    feedback.pushInfo(f"reading {dataset.RasterXSize} x {dataset.RasterYSize} cells of band {band}")
    values = raster_band.ReadAsArray().astype(np.float64)
    nodata = raster_band.GetNoDataValue()
    if nodata is not None:
        values[values == nodata] = np.nan
    mask_flags = raster_band.GetMaskFlags()
    if not mask_flags & gdal.GMF_ALL_VALID and not mask_flags & gdal.GMF_NODATA:
        values[raster_band.GetMaskBand().ReadAsArray() == 0] = np.nan
    values[~np.isfinite(values)] = np.nan
    return values, (x0, y0, dx, -dy)


def raster_target_crs(layer, requested: QgsCoordinateReferenceSystem, feedback) -> QgsCoordinateReferenceSystem:
    """The CRS to mesh a raster in: ``requested`` where valid; the raster's own when projected
    in metres; else the UTM zone of its extent."""
    if requested is not None and requested.isValid():
        if requested.isGeographic():
            raise QgsProcessingException(f"TARGET_CRS {_describe(requested)} is in degrees; choose a projected CRS "
                                         "in metres, or leave it empty to let AutoMesh pick the UTM zone")
        return requested
    crs = layer.crs()
    if not crs.isValid():
        raise QgsProcessingException("the raster has no CRS; set it in the layer's properties or give TARGET_CRS")
    if _is_metres(crs):
        return crs
    extent = layer.extent()
    corners = np.array([[extent.xMinimum(), extent.yMinimum()], [extent.xMaximum(), extent.yMaximum()]])
    lonlat = core_crs.transform_xy(corners, crs_for_core(crs), WGS84)
    authid = core_crs.utm_crs_for_extent(lonlat[0, 0], lonlat[0, 1], lonlat[1, 0], lonlat[1, 1])
    target = QgsCoordinateReferenceSystem(authid)
    feedback.pushInfo(f"raster CRS {_describe(crs)} is not projected in metres; meshing in {authid}")
    return target
