"""Benchmark tables, printed as they are measured and written into docs/benchmarks.md.

Every table has a key. In docs/benchmarks.md its text stands between ``<!-- bench:KEY -->`` and
``<!-- /bench:KEY -->``, with the date, the command and the machine that measured it; only the
script that measures a table rewrites it (a table whose markers are missing is added at the end
of the file). The prose round the tables is written by hand.

    with Table("fidelity/Shinnecock Inlet") as out:
        out("| method | iou |")
"""

from __future__ import annotations

import datetime
import re
import sys
import time
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "benchmarks.md"


def command() -> str:
    """The command line that runs this script, as a user types it in a checkout."""
    script = Path(sys.argv[0]).resolve()
    try:
        script = script.relative_to(ROOT)
    except ValueError:
        pass
    return " ".join([".venv/bin/python", str(script), *sys.argv[1:]])


def write_block(key: str, text: str, doc: Path = DOC) -> None:
    """Put ``text`` between the markers of ``key`` in ``doc``."""
    begin, end = f"<!-- bench:{key} -->", f"<!-- /bench:{key} -->"
    block = f"{begin}\n{text.strip()}\n{end}"
    current = doc.read_text() if doc.exists() else "# Benchmarks\n"
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    if pattern.search(current):
        updated = pattern.sub(lambda _: block, current, count=1)
    else:
        updated = current.rstrip("\n") + f"\n\n{block}\n"
    doc.write_text(updated if updated.endswith("\n") else updated + "\n")


class Table:
    """Lines printed at once and, when the ``with`` block ends without an error and ``write``
    is true, saved under ``key`` in docs/benchmarks.md."""

    def __init__(self, key: str, write: bool = True) -> None:
        self.key, self.write = key, write
        self.lines: List[str] = []

    def __call__(self, text: str = "") -> None:
        print(text, flush=True)
        self.lines.append(text)

    def __enter__(self) -> Table:
        return self

    def __exit__(self, kind, value, traceback) -> bool:
        if kind is None and self.write:
            from machine import machine_line

            stamp = (f"*Measured on {datetime.date.today().isoformat()} with `{command()}` "
                     f"({machine_line()}).*")
            write_block(self.key, stamp + "\n\n" + "\n".join(self.lines).strip("\n"))
            print(f"(written to {DOC.relative_to(ROOT)}: {self.key})", flush=True)
        return False


def add_write_option(parser) -> None:
    """``--no-write``: print the tables only, leaving docs/benchmarks.md as it is."""
    parser.add_argument("--no-write", dest="write", action="store_false",
                        help="print the tables only; do not update docs/benchmarks.md")


class StageClock:
    """The seconds of a run's stages, each ended by the first log line that starts with one of
    its prefixes: ``stages`` is ``((prefixes, stage), ...)`` in order. Call it with each log
    line (it returns the seconds since the start); :meth:`seconds` then shares out the run."""

    def __init__(self, stages: Sequence[Tuple[Tuple[str, ...], str]]) -> None:
        self.stages = stages
        self.ends: Dict[str, float] = {}
        self.started = time.perf_counter()

    def __call__(self, message: str) -> float:
        now = time.perf_counter() - self.started
        for prefixes, stage in self.stages:
            if message.startswith(prefixes) and stage not in self.ends:
                self.ends[stage] = now
        return now

    def seconds(self, rest: str = "rest") -> Tuple[Dict[str, float], float]:
        """``({stage: seconds, rest: the time after the last}, total seconds)``, the total now."""
        total = time.perf_counter() - self.started
        seconds, before = {}, 0.0
        for _, stage in self.stages:
            at = self.ends.get(stage, before)
            seconds[stage] = at - before
            before = at
        seconds[rest] = total - before
        return seconds, total
