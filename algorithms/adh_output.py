"""Writing the AdH files of a Mesh from an algorithm, and loading the mesh into QGIS afterwards."""

from __future__ import annotations

from pathlib import Path

from qgis.core import QgsProcessingContext, QgsProcessingUtils

from ..core import adh
from ..core.mesh import Mesh
from .adapter.crs import qgis_crs
from .styles import StylePostProcessor, kept_alive, style_mesh_layer


def mesh_layer_hint():
    hints = getattr(QgsProcessingUtils, "LayerHint", None)
    return getattr(hints, "Mesh", None) if hints is not None else None


def load_mesh_on_completion(path: str, name: str, crs_text, context) -> None:
    hint = mesh_layer_hint()
    try:
        details = QgsProcessingContext.LayerDetails(name, context.project(), name, hint)
    except TypeError:  # a QGIS whose layer-type hints moved: it then guesses the type from the file
        details = QgsProcessingContext.LayerDetails(name, context.project(), name)
    crs = qgis_crs(crs_text)

    def give_crs_and_style(layer) -> None:  # 2DM files store no CRS
        layer.setCrs(crs)
        style_mesh_layer(layer)

    details.setPostProcessor(kept_alive(StylePostProcessor(give_crs_and_style)))
    context.addLayerToLoadOnCompletion(path, details)


def export_adh_files(path: str, mesh: Mesh, *, water_surface: float, context, feedback, open_boundaries=(),
                     duration_s: float = 3600.0, time_step: float = 10.0, load: bool = True) -> dict:
    """Write mesh, .prj, .hot and .bc of ``mesh`` at ``path``; load the mesh when done. Returns paths."""
    if Path(path).suffix.lower() not in adh.MESH_EXTENSIONS:
        path = str(Path(path).with_suffix(".2dm"))
    paths = adh.write(path, mesh, water_surface=water_surface, open_boundaries=open_boundaries,
                      duration_s=duration_s, time_step=time_step)
    feedback.pushInfo("AdH files: " + ", ".join(str(p) for p in paths.values()))
    other = adh.shadowing_mesh(path)
    if other is not None:
        feedback.pushWarning(f"{other.name} is beside {Path(path).name}: AdH 4.31 reads the .3dm when both exist; "
                             "delete the one you do not mean to run")
    if "faces" in paths:
        feedback.pushInfo(f"{paths['faces'].name} (empty) is beside the .3dm: AdH 4.31 reads a .3dm without it "
                          "as a 3D mesh; AdH 4.31 and later read a 2D mesh from BASE.2dm, older AdH 4.x and SMS "
                          "from BASE.3dm")
    highest = int(mesh.materials.max())
    unused = sorted(set(range(1, highest + 1)) - set(mesh.materials.tolist()))
    if unused:
        feedback.pushInfo(f"materials 1..{highest} all get cards in the .bc (AdH checks every id up to the "
                          f"highest); ids {', '.join(map(str, unused[:10]))}{' ...' if len(unused) > 10 else ''} "
                          "have no element")
    for boundary in open_boundaries:
        feedback.pushInfo(boundary.describe(mesh))
    if load:
        load_mesh_on_completion(str(paths["mesh"]), Path(path).stem, mesh.crs, context)
    return {kind: str(p) for kind, p in paths.items()}
