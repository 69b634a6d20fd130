"""Keep freed memory for reuse while a mesh is made (glibc only; a no-op elsewhere).

The pipeline works on arrays of tens of megabytes, made and freed one after another. glibc
hands every block above its mmap threshold (at most 32 MB) straight back to the system and
maps fresh, zeroed pages for the next one; on a virtual machine each such page costs a fault.
Measured on this project's 2-core VM, a million nodes: 8.6 s with glibc's defaults, 7.3 s with
freed blocks kept for reuse. :func:`reuse_freed_memory` raises the thresholds for the run and
afterwards sets glibc's defaults back and returns the free memory to the system (malloc_trim),
so the host application (QGIS) keeps its usual footprint.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import sys
import threading
from contextlib import contextmanager
from typing import Iterator, Optional

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_KEEP = 1 << 30  # blocks up to 1 GiB come from (and go back to) the heap during a run
_GLIBC_DEFAULT = 128 * 1024  # glibc's initial mmap and trim thresholds

_lock = threading.Lock()
_depth = 0
_libc: Optional[ctypes.CDLL] = None


def _glibc() -> Optional[ctypes.CDLL]:
    global _libc
    if _libc is None and sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        except OSError:
            return None
        if not hasattr(libc, "gnu_get_libc_version"):  # only glibc has it (musl does not)
            return None
        _libc = libc
    return _libc


@contextmanager
def reuse_freed_memory() -> Iterator[None]:
    """Within the block, freed large arrays are kept for the next ones; nested uses share it."""
    global _depth
    libc = _glibc()
    if libc is None:
        yield
        return
    with _lock:
        _depth += 1
        if _depth == 1:
            libc.mallopt(_M_MMAP_THRESHOLD, _KEEP)
            libc.mallopt(_M_TRIM_THRESHOLD, _KEEP)
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0:
                libc.mallopt(_M_MMAP_THRESHOLD, _GLIBC_DEFAULT)
                libc.mallopt(_M_TRIM_THRESHOLD, _GLIBC_DEFAULT)
                libc.malloc_trim(0)


def reusing_freed_memory(function):
    """Decorator: run ``function`` inside :func:`reuse_freed_memory`."""

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with reuse_freed_memory():
            return function(*args, **kwargs)

    return wrapper
