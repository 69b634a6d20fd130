"""Print the summary of `make demo` from qgis_process's JSON answer: counts, CRS and files."""

import json
import sys
from pathlib import Path


def main(path: str, route_path: str = "") -> int:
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
    if route_path and Path(route_path).exists():
        route = json.loads(Path(route_path).read_text())
        for line in route.get("log", {}).get("info", []):
            if line.startswith("route:"):
                print(f"  vessel of 1.0 m draft, sea to basin: {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*(sys.argv[1:] or ["out/demo.json"])))
