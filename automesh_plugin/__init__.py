"""The QGIS plugin class and the Processing provider."""
