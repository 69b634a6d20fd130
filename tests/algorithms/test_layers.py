"""The adapter on real QGIS layers: points to arrays (one pass, the CRS on arrays), a Mesh to
features, and the writers leave the Mesh as it is."""

import numpy as np
import pytest
import shapely
from qgis.core import QgsCoordinateReferenceSystem, QgsProcessingContext, QgsProcessingFeedback, QgsVectorLayer

from automesh.algorithms import layers
from automesh.core import find_boundary, generate_mesh
from automesh.core.crs import transform_xy

from ..conftest import memory_points, random_xyz


class CountingSource:
    """A feature source that counts how often it is read."""

    def __init__(self, layer):
        self.layer, self.reads = layer, 0

    def __getattr__(self, name):
        return getattr(self.layer, name)

    def getFeatures(self, *args):  # noqa: N802 (QGIS's name)
        self.reads += 1
        return self.layer.getFeatures(*args)

    def sourceCrs(self):  # noqa: N802
        return self.layer.crs()


def test_a_geographic_layer_is_read_once_and_transformed_on_arrays(qgis_app):
    xyz = random_xyz(300, seed=2)
    xyz[:, 0] = -72.5 + xyz[:, 0] / 1000 * 0.05
    xyz[:, 1] = 40.7 + xyz[:, 1] / 1000 * 0.05
    source = CountingSource(memory_points(xyz, crs="EPSG:4326"))
    points = layers.read_scatter(source, "", QgsCoordinateReferenceSystem(), QgsProcessingContext(),
                                 QgsProcessingFeedback())
    assert source.reads == 1
    assert points.crs.authid() == "EPSG:32618"
    np.testing.assert_allclose(points.xyz[:, :2], transform_xy(xyz[:, :2], "EPSG:4326", "EPSG:32618"), atol=1e-6)
    np.testing.assert_array_equal(points.xyz[:, 2], xyz[:, 2])


def memory_sink(geometry: str, spec):
    layer = QgsVectorLayer(f"{geometry}?crs=EPSG:32618", "out", "memory")
    layer.dataProvider().addAttributes(list(layers.fields_of(spec)))
    layer.updateFields()
    return layer


def test_writers_take_a_mesh_and_leave_it_as_it_is(qgis_app):
    xyz = random_xyz(400, seed=5, offset=(583000.0, 4507000.0))
    mesh = generate_mesh(xyz, crs="EPSG:32618")
    nodes, triangles, materials = mesh.nodes.copy(), mesh.triangles.copy(), mesh.materials.copy()
    triangle_layer = memory_sink("PolygonZ", layers.MESH_FIELDS)
    assert layers.write_triangles(triangle_layer.dataProvider(), mesh, QgsProcessingFeedback()) == triangles.shape[0]
    boundary_layer = memory_sink("PolygonZ", layers.BOUNDARY_FIELDS)
    layers.write_boundary(boundary_layer.dataProvider(), mesh.boundary)
    node_layer = memory_sink("PointZ", layers.NODE_FIELDS)
    layers.write_nodes(node_layer.dataProvider(), mesh)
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
    layer = memory_sink("PolygonZ", layers.BOUNDARY_FIELDS)
    layers.write_boundary(layer.dataProvider(), found.polygon)
    feature = next(layer.getFeatures())
    outer = feature.geometry().constGet().exteriorRing()
    z = [outer.zAt(i) for i in range(outer.numPoints())]
    ring = found.rings[0]
    np.testing.assert_array_equal(z, sample_xyz[np.r_[ring, ring[:1]], 2])
    assert shapely.from_wkb(bytes(feature.geometry().asWkb())).equals(found.polygon.geoms[0]
                                                                      if hasattr(found.polygon, "geoms") else found.polygon)


def test_a_triangle_layer_reads_to_corner_arrays(qgis_app):
    mesh = generate_mesh(random_xyz(200, seed=8, offset=(583000.0, 4507000.0)), material=3)
    layer = memory_sink("PolygonZ", layers.MESH_FIELDS)
    layers.write_triangles(layer.dataProvider(), mesh, QgsProcessingFeedback())
    corners, ids, materials = layers.read_triangle_layer(layer, QgsProcessingFeedback())
    np.testing.assert_array_equal(corners, mesh.nodes[mesh.triangles])
    np.testing.assert_array_equal(ids, mesh.triangles + 1)
    assert set(materials.tolist()) == {3.0}
