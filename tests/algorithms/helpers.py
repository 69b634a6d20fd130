"""What every algorithm test uses: running an algorithm through processing.run, the layers
of its results, the sample as a layer, and a feedback that keeps the log."""

from qgis.core import QgsProcessingContext, QgsProcessingFeedback, QgsProject, QgsRasterLayer, QgsVectorLayer

from ..conftest import ROOT

SAMPLE_CSV = ROOT / "samples" / "harbour.csv"
SAMPLE_BOUNDARIES = ROOT / "samples" / "harbour_open_boundaries.geojson"


def run(algorithm, parameters, context=None, feedback=None):
    """``(results, context)`` of ``algorithm`` run on ``parameters`` in the test project."""
    import processing

    context = context or QgsProcessingContext()
    context.setProject(QgsProject.instance())
    return processing.run(algorithm, parameters, context=context, feedback=feedback or QgsProcessingFeedback()), context


GENERATE_OUTPUTS = {"OUTPUT_BOUNDARY": "memory:", "OUTPUT_MESH": "memory:", "OUTPUT_DROPPED": "memory:"}


def generate(parameters, context=None, feedback=None):
    """automesh:generatemesh with its layers in memory unless ``parameters`` say otherwise."""
    return run("automesh:generatemesh", {**GENERATE_OUTPUTS, **parameters}, context, feedback)


def as_layer(value, context):
    """The layer a result ``value`` names (a layer already, or an id in ``context``)."""
    return value if isinstance(value, (QgsVectorLayer, QgsRasterLayer)) else context.getMapLayer(value)


def layer_of(result, key, context):
    return as_layer(result[key], context)


def sample_layer():
    uri = f"file://{SAMPLE_CSV}?type=csv&delimiter=,&xField=lon&yField=lat&crs=EPSG:4326"
    layer = QgsVectorLayer(uri, "harbour", "delimitedtext")
    assert layer.isValid()
    return layer


class LogRecorder(QgsProcessingFeedback):
    """A feedback that keeps every info line (``infos``) and warning (``warnings``)."""

    def __init__(self):
        super().__init__()
        self.infos = []
        self.warnings = []

    def pushInfo(self, info):  # noqa: N802
        self.infos.append(info)

    def pushWarning(self, warning):  # noqa: N802
        self.warnings.append(warning)
