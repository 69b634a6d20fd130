"""automesh:rastermesh: a mesh of the water of a bathymetry raster, bounded where its bed crosses the level."""

from __future__ import annotations

import time

import numpy as np
from qgis.core import (
    QgsProcessingException,
    QgsProcessingParameterBand,
    QgsProcessingParameterCrs,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterNumber,
    QgsProcessingParameterRasterLayer,
)

from ..core.raster import CONTOUR_TOLERANCE, NEAR_RING, Grid, raster_mesh
from ..core.windows import windowed_raster_mesh
from . import compat
from .adapter.cluster import cluster_choice
from .adapter.crs import crs_for_core
from .adapter.feedback import core_progress, multi_step
from .adapter.points import PointSet
from .adapter.raster import MAX_RASTER_CELLS, raster_cells, raster_file, raster_target_crs, read_raster
from .adapter.readers import read_breaklines
from .adh_output import export_adh_files
from .base import AutoMeshAlgorithm
from .mesh_outputs import MeshOutputNames, add_mesh_outputs, write_mesh_outputs
from .parameters import (
    QUALITY_ADVANCED_HELP,
    AdhParameterNames,
    QualityParameterNames,
    add_adh_parameters,
    add_numbering_parameter,
    add_quality_parameters,
    adh_choice,
    check_quality_parameters,
    numbering_choice,
    quality_choice,
)
from .shoreline_parameters import ShorelineParameterNames

HELP = f"""
<p>Meshes the water of a bathymetry or topobathy raster (GEBCO, NOAA coastal relief or CUDEM
tiles, a lidar DEM): the water is where the bed lies below the shoreline level, and its boundary
is where the bed crosses that level: the level's contour of the surface bilinear between the cell
centres (the same surface every node's depth is read from), simplified at {CONTOUR_TOLERANCE:g} of a cell.
Every island and separate water body is a ring of it; the nodes on the contour take the level as
their depth (AdH starts them just wet), so the mesh reaches the raster's shore, not its last wet
cell. The same outputs and AdH files as <i>Generate mesh from scatter set</i>.</p>
<h3>Parameters</h3>
<ul>
<li><b>Bathymetry raster</b> (INPUT) and <b>band</b> (BAND). Nodata cells are neither water nor
mesh: the shore runs half-way between them and the water. A raster of more than
{MAX_RASTER_CELLS // 1_000_000} million cells (a VRT of tiles, a COG) is read by windows, never whole,
for NODES=1 with SHORE=0; the windows and Gmsh's strips run as Dask tasks where Dask is
installed (a local cluster, or the scheduler of the Processing setting "Dask scheduler address"
or of AUTOMESH_DASK_SCHEDULER).</li>
<li><b>Depth convention</b> (DEPTH_CONVENTION): 0 = the values are depths, positive down; 1 = bed
elevations, positive up (default: GEBCO, CUDEM and DEMs hold elevations).</li>
<li><b>Shoreline level</b> (SHORELINE_LEVEL): water where the bed elevation is below it (0 by
default; it must lie within the raster's range).</li>
<li><b>Shore</b> (SHORE): 0 = the level's contour (default); 1 = the wet cells' own edges, a
staircase at the cell size, half a cell outside the wet cells' centres (cells that meet only at a
corner are joined through a cell beside them, so every ring is simple).</li>
<li><b>Smallest water body</b> (MIN_AREA, cells): water bodies smaller than this are left out (their
wet cells reported as dropped cells; marsh ponds, pixel noise).</li>
<li><b>Smallest island</b> (MIN_ISLAND, cells): islands smaller than this are meshed over, their
depth the nearest water's; larger ones stay open. The log counts the water bodies meshed and the
islands open, and names those left out or meshed over.</li>
<li><b>Water bodies</b> (KEEP): 0 = every one of at least MIN_AREA (default); 1 = the largest only
(one estuary or lake); 2 = those that reach the raster's edge (the water open to the sea), of at
least MIN_AREA.</li>
<li><b>Stride</b> (STRIDE, NODES=0): the centre of every STRIDE-th wet cell in each direction is a
node (1 = every cell); the rings have vertices STRIDE cells apart at most (the contour simplified at
STRIDE times {CONTOUR_TOLERANCE:g} of a cell), and the centres nearer the rings than {NEAR_RING:g} of that
are left out.</li>
<li><b>Target CRS</b> (TARGET_CRS): empty = the raster's CRS when projected in metres, else its
UTM zone.</li>
<li><b>Mesh nodes</b> (NODES): 0 = the wet cells' centres and the rings' vertices are the nodes
(default); 1 = a quality mesh of the water at the element size asked for, its rings resampled
along the contour at the element size, each node's depth bilinear from the raster. Needs Gmsh
(<code>python3 -m pip install gmsh</code>) or PythonCDT (see MESHER).</li>
<li><b>Element size</b> (ELEMENT_SIZE, m, NODES=1): 0 = the size at which a uniform mesh of the
water would have as many nodes as there are wet cells.</li>
""" + QUALITY_ADVANCED_HELP.replace("DEPTH_METHOD 0 = automatic, 1 = linear, 2 = mean", "DEPTH_METHOD (not "
                                    "used: the depths are bilinear)") + """
<li><b>Breaklines</b> (BREAKLINES, optional lines, NODES=1): lines the element edges follow.</li>
<li>MATERIAL, NUMBERING, WATER_SURFACE: as in <i>Generate mesh from scatter set</i>.</li>
</ul>
<h3>Outputs</h3>
<ul><li>OUTPUT_BOUNDARY (the water polygon), OUTPUT_MESH, OUTPUT_DROPPED (the wet cells of the water
bodies left out, with the reason; node_id is the cell's 1-based number, row by row), OUTPUT_NODES
(depth_source "shore" on the contour, "raster" elsewhere), OUTPUT_ADH: as in <i>Generate mesh from
scatter set</i>.</li></ul>
"""
SHORE_OPTIONS = (("contour", "The level's contour, bilinear between the cell centres"),
                 ("cells", "The wet cells' edges (a staircase at the cell size)"))
KEEP_OPTIONS = (("all", "Every water body of at least the smallest area"),
                ("largest", "The largest water body only"),
                ("edge", "The water bodies that reach the raster's edge (open to the sea)"))


class RasterMesh(QualityParameterNames, ShorelineParameterNames, AdhParameterNames, MeshOutputNames, AutoMeshAlgorithm):
    INPUT = "INPUT"
    BAND = "BAND"
    SHORELINE_LEVEL = "SHORELINE_LEVEL"
    SHORE = "SHORE"
    MIN_AREA = "MIN_AREA"
    MIN_ISLAND = "MIN_ISLAND"
    KEEP = "KEEP"
    STRIDE = "STRIDE"
    TARGET_CRS = "TARGET_CRS"
    MATERIAL = "MATERIAL"

    NAME = "rastermesh"
    DISPLAY_NAME = "Generate mesh from bathymetry raster"
    HELP = HELP

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterRasterLayer(self.INPUT, self.tr("Bathymetry raster")))
        self.addParameter(QgsProcessingParameterBand(self.BAND, self.tr("Band"), defaultValue=1,
                                                     parentLayerParameterName=self.INPUT, optional=True))
        add_adh_parameters(self, advanced=False, convention=1)  # rasters (GEBCO, CUDEM, DEMs) hold elevations
        self.addParameter(QgsProcessingParameterNumber(
            self.SHORELINE_LEVEL, self.tr("Shoreline level (water where the bed elevation is below it)"),
            type=compat.NUMBER_DOUBLE, defaultValue=0.0))
        self.addParameter(QgsProcessingParameterEnum(
            self.SHORE, self.tr("Shore"), [self.tr(label) for _, label in SHORE_OPTIONS], defaultValue=0))
        self.addParameter(QgsProcessingParameterNumber(
            self.MIN_AREA, self.tr("Smallest water body meshed (cells)"), type=compat.NUMBER_INTEGER,
            defaultValue=4, minValue=1))
        self.addParameter(QgsProcessingParameterNumber(
            self.MIN_ISLAND, self.tr("Smallest island left open (cells)"), type=compat.NUMBER_INTEGER,
            defaultValue=4, minValue=1))
        self.addParameter(QgsProcessingParameterEnum(
            self.KEEP, self.tr("Water bodies meshed"), [self.tr(label) for _, label in KEEP_OPTIONS], defaultValue=0))
        self.addParameter(QgsProcessingParameterNumber(
            self.STRIDE, self.tr("Stride: every n-th wet cell is a node (NODES=0)"), type=compat.NUMBER_INTEGER,
            defaultValue=1, minValue=1))
        self.addParameter(QgsProcessingParameterCrs(
            self.TARGET_CRS, self.tr("Target CRS, projected in metres (empty: raster CRS or UTM zone)"), optional=True))
        self.addParameter(QgsProcessingParameterNumber(
            self.MATERIAL, self.tr("Material"), type=compat.NUMBER_INTEGER, defaultValue=1, minValue=1))
        add_quality_parameters(self)
        self.addParameter(QgsProcessingParameterFeatureSource(
            self.BREAKLINES, self.tr("Breaklines (NODES=1: element edges follow them)"), [compat.SOURCE_LINE],
            optional=True))
        add_numbering_parameter(self)
        add_mesh_outputs(self, dropped="Dropped cells", nodes="Mesh nodes (AdH id)")

    def checkParameterValues(self, parameters, context):  # noqa: N802
        ok, message = check_quality_parameters(self, parameters, context)
        if ok and parameters.get(self.BREAKLINES) and quality_choice(self, parameters, context) is None:
            return False, "BREAKLINES with a raster are followed by the quality mesh: set NODES=1 (needs Gmsh or PythonCDT)"
        return (ok, message) if not ok else super().checkParameterValues(parameters, context)

    def run_algorithm(self, parameters, context, feedback):
        started = time.perf_counter()
        quality = quality_choice(self, parameters, context)
        z_is_depth, surface = adh_choice(self, parameters, context)
        numbering = numbering_choice(self, parameters, context)
        layer = self.parameterAsRasterLayer(parameters, self.INPUT, context)
        band = self.parameterAsInt(parameters, self.BAND, context) or 1
        adh_path = self.parameterAsFileOutput(parameters, self.OUTPUT_ADH, context)
        steps = multi_step(4, feedback)
        steps.setCurrentStep(0)
        shore = SHORE_OPTIONS[self.parameterAsEnum(parameters, self.SHORE, context)][0]
        cell_count = raster_cells(layer)
        by_windows = cell_count > MAX_RASTER_CELLS
        if by_windows:
            if quality is None or shore != "contour":
                raise QgsProcessingException(
                    f"the raster has {cell_count / 1e6:,.0f} million cells (more than {MAX_RASTER_CELLS / 1e6:.0f} "
                    "million): it is read by windows, for the quality mesh along the level's contour only; set NODES=1 "
                    "with an ELEMENT_SIZE and SHORE=0, or clip the raster ('Clip raster by extent') or resample it to "
                    "larger cells ('Warp (reproject)')")
            source = raster_file(layer, band)
            feedback.pushInfo(f"{cell_count:,} cells: read by windows, never whole")
        else:
            values, (x0, y0, dx, dy) = read_raster(layer, band, steps)
            source = Grid(values=values, x0=x0, y0=y0, dx=dx, dy=dy, crs=crs_for_core(layer.crs()))
        target = raster_target_crs(layer, self.parameterAsCrs(parameters, self.TARGET_CRS, context), steps)
        breaklines = read_breaklines(self, parameters, target, context)
        feedback.pushInfo(f"reading: {time.perf_counter() - started:.1f} s")

        steps.setCurrentStep(1)
        options = dict(shoreline_level=self.parameterAsDouble(parameters, self.SHORELINE_LEVEL, context),
                       z_is_depth=z_is_depth, min_area_cells=self.parameterAsInt(parameters, self.MIN_AREA, context),
                       min_island_cells=self.parameterAsInt(parameters, self.MIN_ISLAND, context),
                       keep=KEEP_OPTIONS[self.parameterAsEnum(parameters, self.KEEP, context)][0], quality=quality,
                       target_crs=crs_for_core(target),
                       material=self.parameterAsInt(parameters, self.MATERIAL, context), numbering=numbering,
                       progress=core_progress(steps), breaklines=breaklines, cluster=cluster_choice())
        if by_windows:
            mesh = windowed_raster_mesh(source, **options)
        else:
            mesh = raster_mesh(source, shore=shore, stride=self.parameterAsInt(parameters, self.STRIDE, context),
                               **options)
        feedback.pushInfo(f"mesh: {mesh.summary()} ({time.perf_counter() - started:.1f} s)")

        steps.setCurrentStep(2)
        cells = PointSet(xyz=np.zeros((0, 3)), fids=range(cell_count), crs=target)  # fid: the cell's index
        results = write_mesh_outputs(self, parameters, context, mesh, cells, target, steps, "dropped cells")
        steps.setCurrentStep(3)
        if adh_path:
            files = export_adh_files(adh_path, mesh, water_surface=surface, context=context, feedback=feedback)
            results[self.OUTPUT_ADH] = files["mesh"]
        feedback.setProgress(100)
        feedback.pushInfo(f"done in {time.perf_counter() - started:.1f} s")
        return results
