"""The adapter on real QGIS layers: points to arrays (one pass, the CRS on arrays), a Mesh to
features, and the writers leave the Mesh as it is."""

import numpy as np
import pytest
import shapely
from qgis.core import QgsCoordinateReferenceSystem, QgsProcessingContext, QgsProcessingFeedback, QgsVectorLayer

from automesh.algorithms.adapter import crs as adapter_crs
from automesh.algorithms.adapter import points as adapter_points
from automesh.algorithms.adapter import readers, writers
from automesh.core import find_boundary, generate_mesh
from automesh.core.crs import transform_xy

from ..conftest import memory_points, random_xyz


def lonlat_points(n=300):
    xyz = random_xyz(n, seed=2)
    xyz[:, 0] = -72.5 + xyz[:, 0] / 1000 * 0.05
    xyz[:, 1] = 40.7 + xyz[:, 1] / 1000 * 0.05
    return xyz


def test_the_target_crs_is_chosen_from_the_arrays_already_read(qgis_app):
    xyz = lonlat_points()
    points = adapter_points.read_points(memory_points(xyz, crs="EPSG:4326"), -1, QgsProcessingFeedback())
    np.testing.assert_array_equal(points.xyz, xyz)
    # choose_target_crs sees only the arrays: the layer is read once, in its own CRS
    target = adapter_crs.choose_target_crs(points.crs, points.xyz[:, :2], QgsCoordinateReferenceSystem(),
                                           QgsProcessingFeedback())
    assert target.authid() == "EPSG:32618"


def test_read_scatter_transforms_the_arrays(automesh_provider):
    xyz = lonlat_points()
    alg = automesh_provider.algorithm("generatemesh")
    points = adapter_points.read_scatter(alg, {"INPUT": memory_points(xyz, crs="EPSG:4326")}, QgsProcessingContext(),
                                 QgsProcessingFeedback())
    assert points.crs.authid() == "EPSG:32618"
    np.testing.assert_allclose(points.xyz[:, :2], transform_xy(xyz[:, :2], "EPSG:4326", "EPSG:32618"), atol=1e-6)
    np.testing.assert_array_equal(points.xyz[:, 2], xyz[:, 2])


def file_layer(tmp_path, driver, suffix, with_z):
    """A point file with Z or a depth field, a NULL depth, a multipoint and a NULL geometry."""
    from osgeo import ogr

    path = str(tmp_path / f"points{suffix}")
    data = ogr.GetDriverByName(driver).CreateDataSource(path)
    layer = data.CreateLayer("points", geom_type=ogr.wkbMultiPoint25D if with_z else ogr.wkbMultiPoint)
    layer.CreateField(ogr.FieldDefn("depth", ogr.OFTReal))
    rows = random_xyz(50, seed=4, offset=(583000.0, 4507000.0)).tolist()
    for k, (x, y, z) in enumerate(rows):
        feature = ogr.Feature(layer.GetLayerDefn())
        coords = f"{x} {y} {z}" if with_z else f"{x} {y}"
        wkt = f"MULTIPOINT{' Z' if with_z else ''} (({coords}), ({coords.replace(str(x), str(x + 1), 1)}))" \
            if k == 7 else f"MULTIPOINT{' Z' if with_z else ''} (({coords}))"
        feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        if k != 3:
            feature.SetField("depth", z)
        layer.CreateFeature(feature)
    layer.CreateFeature(ogr.Feature(layer.GetLayerDefn()))  # no geometry
    data = None
    return path


@pytest.mark.parametrize("driver, suffix", [("GPKG", ".gpkg"), ("ESRI Shapefile", ".shp")])
@pytest.mark.parametrize("with_z", [True, False])
def test_ogr_columns_read_the_same_as_qgis_features(automesh_provider, tmp_path, driver, suffix, with_z):
    path = file_layer(tmp_path, driver, suffix, with_z)
    alg = automesh_provider.algorithm("generatemesh")
    context = QgsProcessingContext()
    location = adapter_points.ogr_location(alg, {"INPUT": path}, "INPUT", context)
    assert location is not None and location[0] == path
    source = alg.parameterAsSource({"INPUT": path}, "INPUT", context)
    for field in ("depth", None):
        index = source.fields().lookupField(field) if field else -1
        if field is None and not with_z:
            continue
        slow = adapter_points.read_points(source, index, QgsProcessingFeedback())
        fast = adapter_points.read_points_ogr(location, field, source.sourceCrs(), QgsProcessingFeedback())
        assert fast is not None
        np.testing.assert_array_equal(fast.xyz, slow.xyz)
        np.testing.assert_array_equal(fast.fids, slow.fids)
        assert fast.empty_fids == slow.empty_fids and len(fast.empty_fids) == 1
        assert np.isnan(slow.xyz[:, 2]).sum() == (1 if field else 0)
        assert slow.xyz.shape[0] == 51, "the multipoint gives two nodes"


def test_a_selection_or_a_memory_layer_is_read_feature_by_feature(automesh_provider, tmp_path):
    from qgis.core import QgsProcessingFeatureSourceDefinition

    path = file_layer(tmp_path, "GPKG", ".gpkg", True)
    alg = automesh_provider.algorithm("generatemesh")
    context = QgsProcessingContext()
    limited = QgsProcessingFeatureSourceDefinition(path, False, 10)
    assert adapter_points.ogr_location(alg, {"INPUT": limited}, "INPUT", context) is None
    assert adapter_points.ogr_location(alg, {"INPUT": memory_points(random_xyz(10))}, "INPUT", context) is None


def memory_sink(geometry: str, spec):
    layer = QgsVectorLayer(f"{geometry}?crs=EPSG:32618", "out", "memory")
    layer.dataProvider().addAttributes(list(writers.fields_of(spec)))
    layer.updateFields()
    return layer


def test_writers_take_a_mesh_and_leave_it_as_it_is(qgis_app):
    xyz = random_xyz(400, seed=5, offset=(583000.0, 4507000.0))
    mesh = generate_mesh(xyz, crs="EPSG:32618")
    nodes, triangles, materials = mesh.nodes.copy(), mesh.triangles.copy(), mesh.materials.copy()
    triangle_layer = memory_sink("PolygonZ", writers.MESH_FIELDS)
    assert writers.write_triangles(triangle_layer.dataProvider(), mesh, QgsProcessingFeedback()) == triangles.shape[0]
    boundary_layer = memory_sink("PolygonZ", writers.BOUNDARY_FIELDS)
    writers.write_boundary(boundary_layer.dataProvider(), mesh.boundary)
    node_layer = memory_sink("PointZ", writers.NODE_FIELDS)
    writers.write_nodes(node_layer.dataProvider(), mesh)
    np.testing.assert_array_equal(mesh.nodes, nodes)
    np.testing.assert_array_equal(mesh.triangles, triangles)
    np.testing.assert_array_equal(mesh.materials, materials)
    first = next(triangle_layer.getFeatures())
    ids = [first["n1"], first["n2"], first["n3"]]
    assert ids == (triangles[0] + 1).tolist()
    corners = [(v.x(), v.y(), v.z()) for v in first.geometry().vertices()][:3]
    np.testing.assert_array_equal(corners, nodes[triangles[0]])
    assert first["min_angle"] == pytest.approx(mesh.quality["min_angle"][0])
    assert node_layer.featureCount() == nodes.shape[0]


def test_the_boundary_keeps_the_z_of_its_ring_nodes(qgis_app, sample_xyz):
    found = find_boundary(sample_xyz)
    layer = memory_sink("PolygonZ", writers.BOUNDARY_FIELDS)
    writers.write_boundary(layer.dataProvider(), found.polygon)
    feature = next(layer.getFeatures())
    outer = feature.geometry().constGet().exteriorRing()
    z = [outer.zAt(i) for i in range(outer.numPoints())]
    ring = found.rings[0]
    np.testing.assert_array_equal(z, sample_xyz[np.r_[ring, ring[:1]], 2])
    assert shapely.from_wkb(bytes(feature.geometry().asWkb())).equals(found.polygon.geoms[0]
                                                                      if hasattr(found.polygon, "geoms") else found.polygon)


def test_a_triangle_layer_reads_to_corner_arrays(qgis_app):
    mesh = generate_mesh(random_xyz(200, seed=8, offset=(583000.0, 4507000.0)), material=3)
    layer = memory_sink("PolygonZ", writers.MESH_FIELDS)
    writers.write_triangles(layer.dataProvider(), mesh, QgsProcessingFeedback())
    corners, ids, materials = readers.read_triangle_layer(layer, QgsProcessingFeedback())
    np.testing.assert_array_equal(corners, mesh.nodes[mesh.triangles])
    np.testing.assert_array_equal(ids, mesh.triangles + 1)
    assert set(materials.tolist()) == {3.0}
