"""Print the summary of `make demo` from qgis_process's JSON answer: counts, CRS and files."""

import json
import sys
from pathlib import Path


def main(path: str) -> int:
    answer = json.loads(Path(path).read_text())
    results = answer.get("results", {})
    print("AutoMesh demo: samples/harbour.csv (WGS 84 lon/lat soundings, depth positive down)")
    print(f"  CRS meshed in : {results.get('OUTPUT_CRS')}")
    print(f"  nodes         : {results.get('NODE_COUNT')}")
    print(f"  elements      : {results.get('ELEMENT_COUNT')}")
    print(f"  dropped nodes : {results.get('DROPPED_COUNT')}")
    print("  files written :")
    folder = Path(path).parent
    for file in sorted(folder.iterdir()):
        if file.suffix in (".gpkg", ".2dm", ".3dm", ".hot", ".bc", ".prj", ".png"):
            print(f"    {file}  ({file.stat().st_size:,} bytes)")
    for line in answer.get("log", {}).get("info", []):
        if line.startswith(("mesh:", "open boundary")):
            print(f"  {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "out/demo.json"))
