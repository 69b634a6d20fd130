"""The feedback bridge: QGIS's feedback to the core's progress and cancel, and back."""

from __future__ import annotations

from qgis.core import (
    QgsProcessingMultiStepFeedback,
)

from ...core.progress import WARNING, Cancelled, Progress

SINK_BATCH = 20000


CHECK_EVERY = 10000  # features between two looks at the cancel button


def multi_step(count: int, feedback):
    """``QgsProcessingMultiStepFeedback`` that also honours a cancel made before it existed."""
    steps = QgsProcessingMultiStepFeedback(count, feedback)
    if feedback.isCanceled():
        steps.cancel()
    return steps


def core_progress(feedback) -> Progress:
    """A core :class:`Progress` that drives ``feedback`` (progress bar, log lines, cancel)."""

    def on_progress(fraction, message):
        if fraction is not None:
            feedback.setProgress(100.0 * fraction)
        if message and message.startswith(WARNING):
            feedback.pushWarning(message[len(WARNING):])
        elif message:
            feedback.pushInfo(message)

    return Progress(on_progress, feedback.isCanceled)


def check_cancelled(feedback) -> None:
    """Raise the core's :class:`Cancelled` (reported by the base class) once the user cancels."""
    if feedback.isCanceled():
        raise Cancelled()
