"""Helpers for writing millions of rows: text lines formatted by C loops, and the garbage
collector paused while they are made."""

from __future__ import annotations

import gc
from contextlib import contextmanager


@contextmanager
def collector_paused():
    """Pause Python's cyclic garbage collector while a loop makes millions of short-lived objects
    that hold no reference cycles (rows, features, slices): its scans would cost a fifth of the
    time. It runs again afterwards, also on an error."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


CHUNK_ROWS = 100_000  # lines per piece of text: small pieces keep the memory flat


def text_rows(template: str, *columns):
    """Yield the text of one ``template % row`` line per row of ``columns`` (arrays of equal
    length), in pieces of CHUNK_ROWS lines, formatted by C loops rather than a Python loop over
    lines. ``%r`` writes a float as the shortest text that reads back to the same double."""
    count = len(columns[0]) if columns else 0
    for start in range(0, count, CHUNK_ROWS):
        stop = min(start + CHUNK_ROWS, count)
        yield "".join(map(template.__mod__, zip(*(column[start:stop].tolist() for column in columns))))
