"""Writing the AdH files of a Mesh from an algorithm, and loading the mesh into QGIS afterwards."""

from __future__ import annotations

from pathlib import Path

from qgis.core import QgsProcessingContext, QgsProcessingUtils

from ..core import adh
from ..core.mesh import Mesh
from .layers import qgis_crs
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


def export_adh_files(path: str, mesh: Mesh, *, water_surface: float, context, feedback, load: bool = True) -> dict:
    """Write mesh, .prj, .hot and .bc of ``mesh`` at ``path``; load the mesh when done. Returns paths."""
    if Path(path).suffix.lower() not in adh.MESH_EXTENSIONS:
        path = str(Path(path).with_suffix(".2dm"))
    paths = adh.write(path, mesh, water_surface=water_surface)
    feedback.pushInfo("AdH files: " + ", ".join(str(p) for p in paths.values()))
    if load:
        load_mesh_on_completion(str(paths["mesh"]), Path(path).stem, mesh.crs, context)
    return {kind: str(p) for kind, p in paths.items()}
