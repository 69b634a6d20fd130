"""Render output layers to a PNG with QGIS's own map renderer, in the plugin's styles.

    .venv/bin/python tools/render_png.py OUT.png LAYER [LAYER ...]

Layers are GeoPackages or other OGR files written by the AutoMesh algorithms (mesh, boundary,
dropped nodes, route) or an AdH .2dm/.3dm mesh; they are drawn in the order given, the first at the bottom.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def render(out: Path, paths, size=(1200, 750)) -> Path:
    from qgis.core import (
        QgsMapRendererParallelJob,
        QgsMapSettings,
        QgsMeshLayer,
        QgsRectangle,
        QgsVectorLayer,
    )
    from qgis.PyQt.QtCore import QSize
    from qgis.PyQt.QtGui import QColor

    from automesh.algorithms import styles

    layers = []
    for path in paths:
        path = Path(path)
        if path.suffix.lower() in (".2dm", ".3dm"):
            layer = QgsMeshLayer(str(path), path.stem, "mdal")
            if layer.isValid():
                prj = path.with_suffix(".prj")
                if prj.exists():
                    from qgis.core import QgsCoordinateReferenceSystem

                    layer.setCrs(QgsCoordinateReferenceSystem.fromWkt(prj.read_text().strip()))
                styles.style_mesh_layer(layer)
        else:
            layer = QgsVectorLayer(str(path), path.stem, "ogr")
            if layer.isValid():
                name = path.stem.lower()
                style = (styles.style_dropped_layer if "drop" in name else
                         styles.style_boundary_layer if "bound" in name else
                         styles.style_route_layer if "route" in name else styles.style_mesh_triangles)
                style(layer)
        if not layer.isValid():
            raise SystemExit(f"render_png: cannot open {path}")
        layers.append(layer)
    settings = QgsMapSettings()
    settings.setLayers(list(reversed(layers)))  # the first given is drawn at the bottom
    settings.setDestinationCrs(layers[0].crs())
    extent = QgsRectangle(layers[0].extent())
    for layer in layers[1:]:
        extent.combineExtentWith(layer.extent())
    extent.scale(1.05)
    settings.setExtent(extent)
    settings.setOutputSize(QSize(*size))
    settings.setBackgroundColor(QColor(255, 255, 255))
    job = QgsMapRendererParallelJob(settings)
    job.start()
    job.waitForFinished()
    image = job.renderedImage()
    out.parent.mkdir(parents=True, exist_ok=True)
    if not image.save(str(out), "PNG"):
        raise SystemExit(f"render_png: cannot write {out}")
    return out


def main(argv) -> int:
    if len(argv) < 3:
        raise SystemExit(__doc__)
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from qgis.core import QgsApplication

    app = QgsApplication([], False)
    app.initQgis()
    try:
        print(f"wrote {render(Path(argv[1]), argv[2:])}")
    finally:
        app.exitQgis()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
