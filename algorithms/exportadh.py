"""automesh:exportadh: a mesh triangle layer to AdH files (mesh, hotstart, boundary conditions)."""

from __future__ import annotations

from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputFile,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterNumber,
)

from ..core import mesh_from_corners
from ..core.open_boundaries import make_open_boundaries
from . import compat
from .adapter.crs import crs_for_core
from .adapter.readers import read_open_boundaries, read_triangle_layer
from .adh_output import export_adh_files
from .base import AutoMeshAlgorithm
from .parameters import (
    MESH_FILE_FILTER,
    OPEN_BOUNDARIES_HELP,
    AdhParameterNames,
    OpenBoundaryParameterNames,
    add_adh_parameters,
    add_numbering_parameter,
    add_open_boundary_parameters,
    adh_choice,
    numbering_choice,
    run_choice,
)


class ExportAdh(AdhParameterNames, OpenBoundaryParameterNames, AutoMeshAlgorithm):
    INPUT = "INPUT"
    MATERIAL = "MATERIAL"
    OUTPUT = "OUTPUT"

    NAME = "exportadh"
    DISPLAY_NAME = "Export AdH mesh"
    GROUP = "AdH files"
    GROUP_ID = "adhfiles"
    HELP = (
        "<p>Writes a triangle mesh layer as the input files of an Adaptive Hydraulics (AdH) run: the "
        "mesh (BASE.2dm or BASE.3dm), the hotstart BASE.hot (initial depth per node, negative where "
        "dry), the boundary conditions BASE.bc (walls closed, the open boundaries you draw, every "
        "material, Manning friction, run control) and BASE.prj. Run it with <code>adh BASE</code>. AdH "
        "4.31 and later read a 2D mesh from BASE.2dm; older AdH and SMS projects name it BASE.3dm "
        "(an empty BASE.faces is written beside it, without which AdH 4.31 reads a .3dm as 3D).</p>"
        "<h3>Parameters</h3><ul>"
        "<li>INPUT: triangles, such as the mesh output of AutoMesh (node ids from n1, n2, n3); any "
        "other triangle layer with Z works too (nodes are its distinct vertices). Projected CRS in "
        "metres.</li><li>MATERIAL: material where the layer has no material field.</li>"
        "<li>DEPTH_CONVENTION: 0 = z is depth, positive down (negated to bed elevation); 1 = z is bed "
        "elevation.</li><li>WATER_SURFACE: still-water elevation for the hotstart.</li>"
        "<li>NUMBERING: 0 = renumber the nodes for a small bandwidth (reverse Cuthill-McKee, default; "
        "the AdH ids then differ from the layer's n1, n2, n3), 1 = keep the layer's order.</li>"
        + OPEN_BOUNDARIES_HELP +
        "<li>SNAP_TOLERANCE, DURATION, TIME_STEP: the snap tolerance of the lines and the run, as in "
        "<i>Generate mesh from scatter set</i>.</li></ul>"
        "<h3>Outputs</h3><ul><li>OUTPUT: the mesh file, loaded as a mesh layer; HOTSTART, "
        "BOUNDARY_CONDITIONS and PRJ: the other files.</li></ul>"
    )

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFeatureSource(
            self.INPUT, self.tr("Mesh triangle layer"), [compat.SOURCE_POLYGON]))
        self.addParameter(QgsProcessingParameterNumber(
            self.MATERIAL, self.tr("Material where the layer has none"), type=compat.NUMBER_INTEGER,
            defaultValue=1, minValue=1))
        add_adh_parameters(self, advanced=False)
        add_numbering_parameter(self)
        add_open_boundary_parameters(self)
        self.addParameter(QgsProcessingParameterFileDestination(
            self.OUTPUT, self.tr("AdH mesh file"), MESH_FILE_FILTER))
        self.addOutput(QgsProcessingOutputFile("HOTSTART", self.tr("Hotstart file (.hot)")))
        self.addOutput(QgsProcessingOutputFile("BOUNDARY_CONDITIONS", self.tr("Boundary conditions (.bc)")))
        self.addOutput(QgsProcessingOutputFile("PRJ", self.tr("Projection file (.prj)")))

    def run_algorithm(self, parameters, context, feedback):
        source = self.parameterAsSource(parameters, self.INPUT, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, self.INPUT))
        crs = source.sourceCrs()
        if not crs.isValid():
            raise QgsProcessingException("the mesh layer has no CRS; set it in the layer's properties")
        if crs.isGeographic():
            raise QgsProcessingException(
                "the mesh layer is in degrees; AdH needs a projected CRS in metres: reproject it "
                "(e.g. 'Reproject layer' to the UTM zone) or remesh with a TARGET_CRS")
        material = self.parameterAsInt(parameters, self.MATERIAL, context)
        z_is_depth, surface = adh_choice(self, parameters, context)
        numbering = numbering_choice(self, parameters, context)
        duration, time_step, snap = run_choice(self, parameters, context)
        path = self.parameterAsFileOutput(parameters, self.OUTPUT, context)
        lines, specs = read_open_boundaries(self, parameters, self.OPEN_BOUNDARIES, crs, context)
        corners, ids, materials = read_triangle_layer(source, feedback)
        mesh, notes = mesh_from_corners(corners, ids, materials, default_material=material,
                                        crs=crs_for_core(crs), z_is_depth=z_is_depth)
        mesh = mesh.numbered(numbering)
        if numbering == "bandwidth" and ids is not None:
            notes.append("nodes renumbered for a small bandwidth: the AdH ids differ from the layer's n1, n2, n3 "
                         "(NUMBERING=1 keeps them)")
        for note in notes:
            feedback.pushWarning(note)
        feedback.pushInfo(f"{mesh.nodes.shape[0]} nodes, {mesh.triangles.shape[0]} elements")
        open_boundaries = make_open_boundaries(mesh, lines, specs, tolerance=snap, duration_s=duration,
                                               water_surface=surface)
        files = export_adh_files(path, mesh, water_surface=surface, context=context, feedback=feedback,
                                 open_boundaries=open_boundaries, duration_s=duration, time_step=time_step)
        return {self.OUTPUT: files["mesh"], "HOTSTART": files["hot"],
                "BOUNDARY_CONDITIONS": files["bc"], "PRJ": files.get("prj", "")}
