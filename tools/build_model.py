"""Build models/automesh_step_by_step.model3: detect boundary -> mesh within it -> export AdH.

    .venv/bin/python tools/build_model.py      (needs QGIS; run after changing the step algorithms)

The model takes the input parameters of automesh:generatemesh (cloned from its definitions, so
defaults and ranges are the same), so it gives the same mesh, but for the model area (EXTENT,
REACH): its mesh step meshes the boundary detected by the first (cut by the shoreline), which
the user may edit between the steps. The boundary of the first step is an intermediate the model
makes temporary, and its outputs carry generatemesh's names.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "models" / "automesh_step_by_step.model3"


# Model outputs: child id, the child's output, its description. QGIS names a model's output
# "child:name"; these read as generatemesh's own output names, with no space to quote.
OUTPUTS = (("mesh", "OUTPUT_BOUNDARY", "Boundary"), ("mesh", "OUTPUT_MESH", "Mesh"),
           ("mesh", "OUTPUT_DROPPED", "Dropped nodes"), ("mesh", "OUTPUT_NODES", "Mesh nodes (AdH id and input row)"),
           ("adh", "OUTPUT", "AdH mesh file"))
# generatemesh's model area: the steps mesh the boundary detected (or edited) instead.
GENERATEMESH_ONLY = ("EXTENT", "REACH")
# Which of the model's parameters (generatemesh's other inputs) each step takes.
STEPS = {
    "boundary": ("automesh:detectboundary", ("INPUT", "Z_FIELD", "TARGET_CRS", "BOUNDARY_METHOD", "TIGHTNESS", "WATER",
                                             "LAND")),
    "mesh": ("automesh:meshwithinboundary", ("INPUT", "Z_FIELD", "TARGET_CRS", "FILTER", "MATERIAL", "WATER", "LAND",
                                             "DEPTH_RASTER", "DEPTH_RASTER_CONVENTION", "DEPTH_RASTER_LAND", "BREAKLINES",
                                             "NODES",
                                             "ELEMENT_SIZE", "SIZE_MODE", "MIN_SIZE", "MAX_SIZE", "SHORE_SIZE",
                                             "GRADING", "CHANNEL_ELEMENTS", "DEPTH_METHOD", "MESHER", "NUMBERING")),
    "adh": ("automesh:exportadh", ("MATERIAL", "DEPTH_CONVENTION", "WATER_SURFACE", "OPEN_BOUNDARIES",
                                   "SNAP_TOLERANCE", "DURATION", "TIME_STEP")),
}


def model_output_name(child: str, output: str) -> str:
    """The name QGIS gives a model output (what scripts pass to qgis_process)."""
    return f"{child}:{'OUTPUT_ADH' if child == 'adh' else output}"


def build(out: Path = OUT) -> Path:
    from qgis.core import (
        QgsProcessingModelAlgorithm,
        QgsProcessingModelChildAlgorithm,
        QgsProcessingModelChildParameterSource,
        QgsProcessingModelOutput,
        QgsProcessingModelParameter,
    )

    from automesh.algorithms.generatemesh import GenerateMesh

    model = QgsProcessingModelAlgorithm("AutoMesh step by step", "Step by step", "stepbystep")
    model.setHelpContent({
        "ALG_DESC": "The CHETN-VI-47 pipeline as three steps: Detect scatter set boundary, Mesh nodes within "
                    "a boundary (the soundings as nodes, or with NODES=1 a quality mesh at ELEMENT_SIZE), Export "
                    "AdH mesh. It takes the parameters of Generate mesh from scatter set and gives the same mesh, but "
                    "for the model area (EXTENT, REACH): with a shoreline and NODES=1 its mesh fills the detected "
                    "boundary cut by the shoreline, not the water out to the shore (edit the boundary between the "
                    "steps, or use Generate mesh); "
                    "its outputs are mesh:OUTPUT_BOUNDARY, mesh:OUTPUT_MESH, mesh:OUTPUT_DROPPED, mesh:OUTPUT_NODES "
                    "(optional) and adh:OUTPUT_ADH. Open it in the graphical modeller to insert your own steps (for "
                    "example editing or simplifying the boundary) between them.",
        "ALG_CREATOR": "AutoMesh for QGIS",
    })
    whole = GenerateMesh()
    whole.initAlgorithm()
    inputs = [definition.clone() for definition in whole.parameterDefinitions()
              if not definition.isDestination() and definition.name() not in GENERATEMESH_ONLY]
    for y, parameter in enumerate(inputs):
        component = QgsProcessingModelParameter(parameter.name())
        component.setPosition(component.position().__class__(120, 60 + 50 * y))
        model.addModelParameter(parameter, component)

    def from_model(*names):
        return {name: [QgsProcessingModelChildParameterSource.fromModelParameter(name)] for name in names}

    for x, (child_id, (algorithm, names)) in enumerate(STEPS.items()):
        step = QgsProcessingModelChildAlgorithm(algorithm)
        step.setChildId(child_id)
        step.setDescription({"boundary": "Detect the boundary", "mesh": "Mesh within the boundary",
                             "adh": "Export the AdH files"}[child_id])
        for name, value in from_model(*names).items():
            step.addParameterSources(name, value)
        if child_id == "mesh":
            step.addParameterSources("BOUNDARY", [QgsProcessingModelChildParameterSource.fromChildOutput("boundary",
                                                                                                       "OUTPUT")])
        if child_id == "adh":
            step.addParameterSources("INPUT", [QgsProcessingModelChildParameterSource.fromChildOutput("mesh",
                                                                                                    "OUTPUT_MESH")])
            # The mesh step numbered the nodes already (NUMBERING): keep its ids in the AdH files.
            step.addParameterSources("NUMBERING", [QgsProcessingModelChildParameterSource.fromStaticValue(1)])
        outputs = {}
        for owner, output, label in OUTPUTS:
            if owner == child_id:
                name = model_output_name(owner, output).split(":", 1)[1]
                model_output = QgsProcessingModelOutput(name, label)
                model_output.setChildOutputName(output)
                model_output.setChildId(child_id)
                outputs[name] = model_output
        step.setModelOutputs(outputs)
        step.setPosition(step.position().__class__(500, 120 + 220 * x))
        model.addChildAlgorithm(step)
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
