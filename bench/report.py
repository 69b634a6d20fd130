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
from pathlib import Path
from typing import List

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
