"""The core's progress and cancellation object.

The Processing algorithms feed it from ``QgsProcessingFeedback``; scripts may pass their own
callbacks or nothing. Long loops call :meth:`Progress.check` often, which raises
:class:`Cancelled` once the caller asks to stop.
"""

from __future__ import annotations

from typing import Callable, Optional

# on_progress(fraction or None, message or None): None as fraction means "a log line only"; a
# message that starts with WARNING is one the user should not miss (the algorithms show it as a warning).
HEARTBEAT = 0.5  # seconds between two reports of a call that cannot report itself
WARNING = "warning: "
ProgressCallback = Callable[[Optional[float], Optional[str]], None]


class Cancelled(Exception):  # noqa: N818 (a state, not an error)
    """The run was cancelled by the caller."""

    def __init__(self, message: str = "the run was cancelled") -> None:
        super().__init__(message)


class Progress:
    """Progress from 0 to 1 with an optional message, plus a cancellation flag.

    ``on_progress(fraction, message)`` receives the overall fraction; ``is_cancelled()`` is polled
    by :meth:`check`. :meth:`step` returns a view that maps its own 0..1 onto a sub-range, so each
    stage reports 0..1 without knowing where it sits in the pipeline.
    """

    def __init__(
        self,
        on_progress: Optional[ProgressCallback] = None,
        is_cancelled: Optional[Callable[[], bool]] = None,
        *,
        start: float = 0.0,
        end: float = 1.0,
    ) -> None:
        self._on_progress = on_progress
        self._is_cancelled = is_cancelled
        self._start = start
        self._end = end

    def report(self, fraction: float, message: Optional[str] = None) -> None:
        """Report ``fraction`` (0..1) of this stage, and check for cancellation."""
        if self._on_progress is not None:
            clamped = min(max(float(fraction), 0.0), 1.0)
            self._on_progress(self._start + (self._end - self._start) * clamped, message)
        self.check()

    def warn(self, message: str) -> None:
        """A log line the user should not miss (shown as a warning by the algorithms)."""
        if self._on_progress is not None:
            self._on_progress(None, WARNING + message)

    def check(self) -> None:
        """Raise :class:`Cancelled` if the caller asked to stop."""
        if self._is_cancelled is not None and self._is_cancelled():
            raise Cancelled()

    def during(self, function: Callable, *args, **kwargs):
        """``function(*args, **kwargs)`` (a long call into C, such as a GEOS buffer of a detailed
        shoreline, which cannot report) run in a thread while this stage's progress creeps
        towards its end every HEARTBEAT seconds and cancellation is checked. On a cancel,
        :class:`Cancelled` is raised at once; the call finishes on its own and is discarded."""
        from concurrent.futures import ThreadPoolExecutor
        from concurrent.futures import TimeoutError as Waiting

        pool = ThreadPoolExecutor(max_workers=1)
        try:
            future = pool.submit(function, *args, **kwargs)
            beats = 0
            while True:
                try:
                    return future.result(timeout=HEARTBEAT)
                except Waiting:
                    beats += 1
                    self.report(1.0 - 0.5 ** (beats / 8.0))
        finally:
            pool.shutdown(wait=False)

    def step(self, start: float, end: float) -> Progress:
        """A progress for the sub-range ``start..end`` (fractions of this one)."""
        span = self._end - self._start
        return Progress(
            self._on_progress,
            self._is_cancelled,
            start=self._start + span * start,
            end=self._start + span * end,
        )


def as_progress(progress: Optional[Progress]) -> Progress:
    """``progress`` itself, or a silent one that never cancels."""
    return progress if progress is not None else Progress()
