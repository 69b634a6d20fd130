"""Where the pieces of big meshes run: the Processing setting "AutoMesh: Dask scheduler address"
(Settings > Options > Processing > Providers > AutoMesh), else the environment (core.tasks)."""

from __future__ import annotations

from qgis.core import QgsProcessingException

from ...core.tasks import ADDRESS_VARIABLE, Cluster, cluster_from_environment

SCHEDULER_SETTING = "AUTOMESH_DASK_SCHEDULER"
SCHEDULER_LABEL = (f"Dask scheduler address (e.g. tcp://10.0.0.5:8786; empty: {ADDRESS_VARIABLE}, else a local "
                   "cluster of this machine's cores)")


def _config():
    """Processing's settings store, where the Processing plugin is loaded (the desktop and
    qgis_process); None elsewhere (a bare script)."""
    try:
        from processing.core.ProcessingConfig import ProcessingConfig, Setting
    except ImportError:
        return None, None
    return ProcessingConfig, Setting


def add_settings(provider) -> None:
    config, setting = _config()
    if config is None:
        return
    config.settingIcons[provider.name()] = provider.icon()
    config.addSetting(setting(provider.name(), SCHEDULER_SETTING, SCHEDULER_LABEL, ""))
    config.readSettings()


def remove_settings() -> None:
    config, _ = _config()
    if config is not None:
        config.removeSetting(SCHEDULER_SETTING)


def cluster_choice() -> Cluster:
    """The :class:`Cluster` of the setting and the environment, or a clear error."""
    config, _ = _config()
    address = ""
    if config is not None:
        try:
            address = str(config.getSetting(SCHEDULER_SETTING) or "")
        except KeyError:
            address = ""
    try:
        return cluster_from_environment(address)
    except ValueError as error:
        raise QgsProcessingException(str(error)) from None
