"""Build models/automesh_step_by_step.model3: detect boundary -> mesh within it -> export AdH.

    .venv/bin/python tools/build_model.py      (needs QGIS; run after changing the step algorithms)

The model exposes the same parameters as automesh:generatemesh, so it gives the same mesh.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "models" / "automesh_step_by_step.model3"


def build(out: Path = OUT) -> Path:
    from qgis.core import (
        QgsProcessingModelAlgorithm,
        QgsProcessingModelChildAlgorithm,
        QgsProcessingModelChildParameterSource,
        QgsProcessingModelOutput,
        QgsProcessingModelParameter,
        QgsProcessingParameterCrs,
        QgsProcessingParameterEnum,
        QgsProcessingParameterFeatureSource,
        QgsProcessingParameterField,
        QgsProcessingParameterNumber,
    )

    from automesh.algorithms import compat
    from automesh.algorithms.parameters import (
        BOUNDARY_METHOD_OPTIONS,
        DEFAULT_BOUNDARY_METHOD,
        DEPTH_OPTIONS,
        FILTER_OPTIONS,
        NODES_OPTIONS,
        SIZE_MODE_OPTIONS,
    )

    model = QgsProcessingModelAlgorithm("AutoMesh step by step", "Step by step", "stepbystep")
    model.setHelpContent({
        "ALG_DESC": "The CHETN-VI-47 pipeline as three steps: Detect scatter set boundary, Mesh nodes within "
                    "a boundary (the soundings as nodes, or with NODES=1 a quality mesh at ELEMENT_SIZE), Export "
                    "AdH mesh. Optional WATER and LAND polygons keep the mesh in the water; optional BREAKLINES "
                    "are followed by element edges. Open it in the graphical modeller to insert your own steps "
                    "(for example editing or simplifying the boundary) between them. It gives the same mesh as "
                    "Generate mesh from scatter set.",
        "ALG_CREATOR": "AutoMesh for QGIS",
    })
    parameters = [
        QgsProcessingParameterFeatureSource("INPUT", "Input point layer (depth nodes)", [compat.SOURCE_POINT]),
        QgsProcessingParameterField("Z_FIELD", "Depth field (empty: the points' Z value)", parentLayerParameterName="INPUT",
                                    type=compat.FIELD_NUMERIC, optional=True),
        QgsProcessingParameterCrs("TARGET_CRS", "Target CRS, projected in metres (empty: input CRS or UTM zone)",
                                  optional=True),
        QgsProcessingParameterEnum("BOUNDARY_METHOD", "Boundary method", [label for _, label in BOUNDARY_METHOD_OPTIONS],
                                   defaultValue=DEFAULT_BOUNDARY_METHOD),
        QgsProcessingParameterNumber("TIGHTNESS", "Boundary tightness (adaptive method)", type=compat.NUMBER_DOUBLE,
                                     defaultValue=1.0, minValue=0.2, maxValue=5.0),
        QgsProcessingParameterEnum("FILTER", "Element filter", [label for _, label in FILTER_OPTIONS], defaultValue=1),
        QgsProcessingParameterNumber("MATERIAL", "Material number of the elements", type=compat.NUMBER_INTEGER,
                                     defaultValue=1, minValue=1),
        QgsProcessingParameterEnum("NODES", "Mesh nodes", [label for _, label in NODES_OPTIONS], defaultValue=0),
        QgsProcessingParameterNumber("ELEMENT_SIZE", "Element size of the quality mesh (m; 0: chosen from the data)",
                                     type=compat.NUMBER_DOUBLE, defaultValue=0.0, minValue=0.0),
        QgsProcessingParameterEnum("SIZE_MODE", "Element size of the quality mesh follows",
                                   [label for _, label in SIZE_MODE_OPTIONS], defaultValue=0),
        QgsProcessingParameterFeatureSource("WATER", "Water polygons (the mesh stays inside them)",
                                            [compat.SOURCE_POLYGON], optional=True),
        QgsProcessingParameterFeatureSource("LAND", "Land polygons (the mesh stays outside them)",
                                            [compat.SOURCE_POLYGON], optional=True),
        QgsProcessingParameterFeatureSource("BREAKLINES", "Breaklines (element edges follow them)",
                                            [compat.SOURCE_LINE], optional=True),
        QgsProcessingParameterEnum("DEPTH_CONVENTION", "Depth convention of z", [label for _, label in DEPTH_OPTIONS],
                                   defaultValue=0),
        QgsProcessingParameterNumber("WATER_SURFACE", "Initial water surface elevation for the hotstart",
                                     type=compat.NUMBER_DOUBLE, defaultValue=0.0),
        QgsProcessingParameterFeatureSource("OPEN_BOUNDARIES", "Open boundaries for AdH (lines: tide, inflow)",
                                            [compat.SOURCE_LINE], optional=True),
        QgsProcessingParameterNumber("DURATION", "Duration of the AdH run (hours)", type=compat.NUMBER_DOUBLE,
                                     defaultValue=1.0, minValue=0.001),
    ]
    for y, parameter in enumerate(parameters):
        component = QgsProcessingModelParameter(parameter.name())
        component.setPosition(component.position().__class__(120, 60 + 70 * y))
        model.addModelParameter(parameter, component)

    def from_model(*names):
        return {name: [QgsProcessingModelChildParameterSource.fromModelParameter(name)] for name in names}

    def child(child_id, algorithm, sources, outputs, x, y):
        step = QgsProcessingModelChildAlgorithm(algorithm)
        step.setChildId(child_id)
        step.setDescription(child_id.replace("_", " ").capitalize())
        for name, value in sources.items():
            step.addParameterSources(name, value)
        model_outputs = {}
        for output_name, label in outputs.items():
            model_output = QgsProcessingModelOutput(label, label)
            model_output.setChildOutputName(output_name)
            model_output.setChildId(child_id)
            model_outputs[label] = model_output
        step.setModelOutputs(model_outputs)
        step.setPosition(step.position().__class__(x, y))
        model.addChildAlgorithm(step)

    child("detect_boundary", "automesh:detectboundary",
          from_model("INPUT", "Z_FIELD", "TARGET_CRS", "BOUNDARY_METHOD", "TIGHTNESS", "WATER", "LAND"),
          {"OUTPUT": "Boundary"}, 450, 120)
    mesh_sources = from_model("INPUT", "Z_FIELD", "TARGET_CRS", "FILTER", "MATERIAL", "NODES", "ELEMENT_SIZE",
                              "SIZE_MODE", "WATER", "LAND", "BREAKLINES")
    mesh_sources["BOUNDARY"] = [QgsProcessingModelChildParameterSource.fromChildOutput("detect_boundary", "OUTPUT")]
    child("mesh_within_boundary", "automesh:meshwithinboundary", mesh_sources,
          {"OUTPUT_MESH": "Mesh", "OUTPUT_DROPPED": "Dropped nodes"}, 450, 300)
    export_sources = from_model("MATERIAL", "DEPTH_CONVENTION", "WATER_SURFACE", "OPEN_BOUNDARIES", "DURATION")
    export_sources["INPUT"] = [QgsProcessingModelChildParameterSource.fromChildOutput("mesh_within_boundary", "OUTPUT_MESH")]
    child("export_adh", "automesh:exportadh", export_sources, {"OUTPUT": "AdH mesh file"}, 450, 480)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not model.toFile(str(out)):
        raise SystemExit(f"could not write {out}")
    return out


if __name__ == "__main__":
    from qgis.core import QgsApplication

    app = QgsApplication([], False)
    app.initQgis()
    print(build(Path(sys.argv[1]) if len(sys.argv) > 1 else OUT))
    app.exitQgis()
