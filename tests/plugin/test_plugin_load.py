"""The plugin as QGIS loads it: metadata.txt, classFactory, initProcessing, provider, unload."""

import configparser

from qgis.core import QgsApplication

from ..conftest import ROOT

EXPECTED_ALGORITHMS = {"generatemesh", "detectboundary", "meshwithinboundary", "exportadh", "importadh"}


def test_metadata_is_complete():
    parser = configparser.ConfigParser()
    parser.read(ROOT / "metadata.txt", encoding="utf-8")
    general = parser["general"]
    for key in ("name", "qgisMinimumVersion", "description", "about", "version", "author", "email",
                "repository", "tracker", "homepage", "category", "tags", "icon", "changelog"):
        assert general.get(key, "").strip(), key
    assert general["name"] == "AutoMesh"
    assert general["qgisMinimumVersion"] == "3.22"
    assert general["supportsQt6"] == "True"
    assert general["hasProcessingProvider"] == "yes"
    assert "CHETN-VI-47" in general["about"]
    assert (ROOT / general["icon"]).exists()


def test_qgis_reads_the_metadata(automesh_provider):
    import qgis.utils

    assert "automesh" in qgis.utils.available_plugins
    assert qgis.utils.pluginMetadata("automesh", "name") == "AutoMesh"
    assert qgis.utils.pluginMetadata("automesh", "hasProcessingProvider") == "yes"


def test_provider_and_algorithms_are_registered(automesh_provider):
    assert automesh_provider.id() == "automesh"
    assert automesh_provider.name() == "AutoMesh"
    assert not automesh_provider.icon().isNull()
    names = {alg.name() for alg in automesh_provider.algorithms()}
    assert EXPECTED_ALGORITHMS <= names
    model_names = {alg.displayName() for alg in automesh_provider.algorithms()}
    assert "AutoMesh step by step" in model_names
    for alg in automesh_provider.algorithms():
        assert alg.shortHelpString(), alg.id()
        assert alg.group(), alg.id()


def test_unload_removes_the_provider_and_init_restores_it(automesh_provider):
    import qgis.utils

    plugin = qgis.utils.plugins["automesh"]
    registry = QgsApplication.processingRegistry()
    plugin.unload()
    assert registry.providerById("automesh") is None
    plugin.initGui()
    assert registry.providerById("automesh") is not None


def test_class_factory_does_not_import_qgis_at_module_level():
    text = (ROOT / "__init__.py").read_text()
    top_level = [line for line in text.splitlines() if line.startswith(("import ", "from "))]
    assert not top_level


def test_algorithms_can_execute_here(automesh_provider):
    for alg in automesh_provider.algorithms():
        ok, message = alg.canExecute()
        assert ok, message


def test_a_shapely_on_another_geos_is_refused_with_the_fix(monkeypatch):
    import shapely

    from automesh.algorithms.base import dependency_problem

    monkeypatch.setattr(shapely, "geos_version", (3, 99, 0))
    problem = dependency_problem()
    assert problem and "--no-binary shapely" in problem
