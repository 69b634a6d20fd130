"""The one adapter between QGIS and the core, one module per job:

- :mod:`.feedback`: QGIS feedback to the core's progress and cancel;
- :mod:`.crs`: QGIS CRS objects to the core's strings, and the one choice of the CRS to mesh in;
- :mod:`.points`: a point layer to the depth nodes (``PointSet``);
- :mod:`.readers`: polygon, line, triangle and mesh layers to arrays and shapely geometries;
- :mod:`.raster`: a raster layer to arrays;
- :mod:`.writers`: a core ``Mesh`` to feature sinks, and :mod:`.gpkg`: to a GeoPackage in bulk.

Nothing else in the plugin converts between the two worlds."""
