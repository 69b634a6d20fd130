"""automesh:generatemesh: the whole CHETN-VI-47 pipeline in one algorithm."""

from __future__ import annotations

import time

from ..core import generate_mesh
from ..core.open_boundaries import SNAP_EDGES, make_open_boundaries
from ..core.remesh import quality_mesh
from .adapter.cluster import cluster_choice
from .adapter.crs import crs_for_core
from .adapter.feedback import core_progress, multi_step
from .adapter.points import read_scatter
from .adapter.raster import read_depth_raster
from .adapter.readers import read_breaklines, read_open_boundaries, read_shoreline
from .adh_output import export_adh_files
from .base import AutoMeshAlgorithm
from .mesh_outputs import MeshOutputNames, add_mesh_outputs, write_mesh_outputs
from .parameters import (
    OPEN_BOUNDARIES_HELP,
    QUALITY_HELP,
    AdhParameterNames,
    BoundaryParameterNames,
    FilterParameterNames,
    OpenBoundaryParameterNames,
    QualityParameterNames,
    ScatterParameterNames,
    add_adh_parameters,
    add_boundary_parameters,
    add_filter_parameters,
    add_numbering_parameter,
    add_open_boundary_parameters,
    add_quality_parameters,
    add_scatter_parameters,
    adh_choice,
    boundary_choice,
    check_mesh_parameters,
    filter_choice,
    numbering_choice,
    quality_choice,
    run_choice,
)
from .shoreline_parameters import (
    BREAKLINES_HELP,
    DEPTH_RASTER_HELP,
    MODEL_AREA_HELP,
    SHORELINE_HELP,
    ShorelineParameterNames,
    add_shoreline_parameters,
    reach_choice,
)

PARAMETERS_HELP = """
<h3>Parameters</h3>
<ul>
<li><b>Input point layer</b> (INPUT): the depth nodes (Point, PointZ or MultiPoint, any provider).</li>
<li><b>Depth field</b> (Z_FIELD): numeric field with the depth; empty = the points' Z value.</li>
<li><b>Target CRS</b> (TARGET_CRS): the projected CRS in metres to mesh in. Empty = the input CRS
when it is projected in metres, otherwise the WGS 84 UTM zone pyproj picks for the data. Never
degrees: AdH rejects elements under 1e-6 square units.</li>
<li><b>Boundary method</b> (BOUNDARY_METHOD): 0 = CHETN-VI-47 boundary tracing (rough boundary
from the bounding rectangle, corner cutting, segment tightening with the failsafe; one outer
ring, no islands); 1 = adaptive (default): the water carved out of the Delaunay triangulation by
the local node spacing, with islands, separate water bodies, graded meshes and survey lines.</li>
<li><b>Boundary tightness</b> (TIGHTNESS, adaptive only): 1 by default; below 1 the boundary hugs
the nodes more closely (more islands open, narrow water more at risk), above 1 it is looser.</li>
<li><b>Element filter</b> (FILTER): 0 = delete elements whose three nodes are boundary nodes
(the paper's rule; can drop nodes), 1 = keep elements whose centroid is inside the boundary
(the paper's proposed fix; default).</li>
<li><b>Material</b> (MATERIAL): material number of every element (>= 1).</li>
""" + SHORELINE_HELP + MODEL_AREA_HELP + DEPTH_RASTER_HELP + BREAKLINES_HELP + QUALITY_HELP + """
<li><b>Depth convention</b> (DEPTH_CONVENTION): 0 = z is depth, positive down (it is negated to
bed elevation in the AdH file); 1 = z is bed elevation, positive up.</li>
<li><b>Initial water surface</b> (WATER_SURFACE): elevation of the still water for the AdH
hotstart; initial depth = surface - bed, negative where the bed is above it (AdH's convention
for dry nodes).</li>
<li><b>Node numbering</b> (NUMBERING): 0 = small bandwidth for AdH's solver (reverse
Cuthill-McKee; default: AdH does not renumber, and its run time follows the bandwidth); 1 = the
input order of the points.</li>
""" + OPEN_BOUNDARIES_HELP + """
<li><b>Snap tolerance</b> (SNAP_TOLERANCE): how far from a line's ends a boundary node may lie (m);
0 = """ + f"{SNAP_EDGES}" + """ boundary edges there, which follows a graded boundary.</li>
<li><b>Duration</b> (DURATION, hours) and <b>time step</b> (TIME_STEP, seconds) of the AdH run.</li>
</ul>
"""

OUTPUTS_HELP = """
<h3>Outputs</h3>
<ul>
<li><b>Boundary</b> (OUTPUT_BOUNDARY): the boundary polygon, vertices at nodes.</li>
<li><b>Mesh</b> (OUTPUT_MESH): one triangle per element with element_id, n1, n2, n3 (node ids of
the AdH file), material, area, min_angle (degrees) and aspect_ratio.</li>
<li><b>Dropped nodes</b> (OUTPUT_DROPPED): every input point that is in no element, with node_id
(its 1-based number in the input), fid, z and the reason.</li>
<li><b>Mesh nodes</b> (OUTPUT_NODES, optional): one point per mesh node with node_id (its AdH id),
input_row (the 1-based number of the input point it is), z, depth_source (sounding, breakline,
soundings_linear, soundings_mean, raster, shore, across_gap or nearest: where z came from) and
data_distance (m to the nearest data point).</li>
<li><b>AdH mesh file</b> (OUTPUT_ADH, optional): BASE.2dm or BASE.3dm with BASE.hot (initial
depths), BASE.bc (boundary conditions: walls closed, the open boundaries, materials, run
control) and BASE.prj, ready for <code>adh BASE</code>. AdH 4.31 and later read a 2D mesh from
.2dm; older AdH and SMS projects name it .3dm (an empty BASE.faces is written beside a .3dm,
without which AdH 4.31 reads it as 3D). The mesh is loaded as a QGIS mesh layer.</li>
<li>NODE_COUNT, ELEMENT_COUNT, DROPPED_COUNT and OUTPUT_CRS (the CRS meshed in).</li>
</ul>
"""


class GenerateMesh(ScatterParameterNames, BoundaryParameterNames, FilterParameterNames, ShorelineParameterNames,
                   QualityParameterNames, AdhParameterNames, OpenBoundaryParameterNames, MeshOutputNames,
                   AutoMeshAlgorithm):

    NAME = "generatemesh"
    DISPLAY_NAME = "Generate mesh from scatter set"
    HELP = (
        "<p>Turns a depth-node scatter set (soundings, survey points or model nodes) into a "
        "finite-element triangle mesh for hydrodynamic models such as Adaptive Hydraulics (AdH), "
        "with no user interaction, by the AutoMesh method of CHETN-VI-47: read the scatter set, "
        "find its boundary, triangulate (Delaunay), delete the elements outside the boundary, and "
        "number the elements for AdH. The boundary comes from the paper's tracing, or (default) "
        "from the adaptive method, which also opens islands, keeps separate water bodies apart and "
        "follows the local node spacing.</p>"
        "<p>Every input point ends up in the mesh or in the dropped-nodes output with a reason.</p>"
        + PARAMETERS_HELP + OUTPUTS_HELP
    )

    def initAlgorithm(self, config=None):  # noqa: N802
        add_scatter_parameters(self)
        add_boundary_parameters(self)
        add_filter_parameters(self)
        add_shoreline_parameters(self, model_area=True, depth_raster=True)
        add_quality_parameters(self)
        add_numbering_parameter(self)
        add_adh_parameters(self)
        add_open_boundary_parameters(self)
        add_mesh_outputs(self)

    def checkParameterValues(self, parameters, context):  # noqa: N802
        ok, message = check_mesh_parameters(self, parameters, context)
        return (ok, message) if not ok else super().checkParameterValues(parameters, context)

    def run_algorithm(self, parameters, context, feedback):
        started = time.perf_counter()
        quality = quality_choice(self, parameters, context)
        method, tightness = boundary_choice(self, parameters, context)
        rule, material = filter_choice(self, parameters, context)
        z_is_depth, surface = adh_choice(self, parameters, context)
        numbering = numbering_choice(self, parameters, context)
        duration, time_step, snap = run_choice(self, parameters, context)
        adh_path = self.parameterAsFileOutput(parameters, self.OUTPUT_ADH, context)

        steps = multi_step(4, feedback)
        steps.setCurrentStep(0)
        points = read_scatter(self, parameters, context, steps)
        target = points.crs
        shoreline = read_shoreline(self, parameters, target, context, steps)
        if parameters.get(self.DEPTH_RASTER) and not quality:
            feedback.pushInfo("DEPTH_RASTER is read with NODES=1 only: with NODES=0 the nodes are the soundings")
        raster, shoreline = read_depth_raster(self, parameters, context, target,
                                              [points.xyz, shoreline.extent if shoreline else None], shoreline,
                                              steps) if quality else (None, shoreline)
        breaklines = read_breaklines(self, parameters, target, context)
        lines, specs = read_open_boundaries(self, parameters, self.OPEN_BOUNDARIES, target, context)
        if lines and not adh_path:
            feedback.pushWarning("OPEN_BOUNDARIES is only used in the AdH files: give OUTPUT_ADH to write them")
        feedback.pushInfo(f"reading: {time.perf_counter() - started:.1f} s")

        steps.setCurrentStep(1)
        stage = time.perf_counter()
        progress = core_progress(steps)
        mesh = generate_mesh(points.xyz, boundary_method=method, filter=rule, material=material,
                             progress=progress.step(0.0, 0.3) if quality else progress, crs=crs_for_core(target),
                             tightness=tightness, z_is_depth=z_is_depth, numbering=numbering, shoreline=shoreline,
                             breaklines=None if quality else breaklines)
        if quality:
            feedback.pushInfo(f"soundings mesh: {mesh.summary()} ({time.perf_counter() - stage:.1f} s)")
            mesh = quality_mesh(mesh, options=quality, material=material, numbering=numbering,
                                progress=progress.step(0.3, 1.0), breaklines=breaklines, shoreline=shoreline,
                                reach=reach_choice(self, parameters, context), raster=raster, cluster=cluster_choice())
        feedback.pushInfo(f"mesh: {mesh.summary()} ({time.perf_counter() - stage:.1f} s)")
        open_boundaries = make_open_boundaries(mesh, lines, specs, tolerance=snap, duration_s=duration,
                                               water_surface=surface) if adh_path else []

        steps.setCurrentStep(2)
        stage = time.perf_counter()
        results = write_mesh_outputs(self, parameters, context, mesh, points, target, steps)
        feedback.pushInfo(f"writing layers: {time.perf_counter() - stage:.1f} s")
        steps.setCurrentStep(3)
        if adh_path:
            stage = time.perf_counter()
            files = export_adh_files(adh_path, mesh, water_surface=surface, context=context, feedback=feedback,
                                     open_boundaries=open_boundaries, duration_s=duration, time_step=time_step)
            results[self.OUTPUT_ADH] = files["mesh"]
            feedback.pushInfo(f"AdH files: {time.perf_counter() - stage:.1f} s")
        feedback.setProgress(100)
        feedback.pushInfo(f"done in {time.perf_counter() - started:.1f} s")
        return results
