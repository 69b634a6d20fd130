"""What the user already has: bathymetry rasters, shorelines (WATER, LAND) and breaklines, on
the real meshes of ../shared/data/real.

    .venv/bin/python bench/bench_user_data.py [--pictures docs/images] [--columns 100,1500] [--speed 4000]

Tables:
  raster      each real mesh rasterised (its bed linear on its triangles, land 5 m above the
              shoreline outside it) at 100 and 1500 cells across; ``rastermesh`` NODES=0 with the
              contour and the cells' shore against the mesh's own shore (its TIN's 0) and GDAL's
              0 m contour of the raster: iou, islands and water bodies of GDAL's open and meshed,
              elements, seconds; NODES=1 at 8 cells: elements, quality, seconds
  estuary     a known smooth shoreline rasterised at 5-50 cells across its channel: iou of both
              shores, and NODES=1's ring vertex spacing
  shoreline   the human mesh's outline as WATER, and its complement as LAND, on its own nodes
              (NODES=0, adaptive): iou and web against the human mesh, beside no shoreline
  breaklines  lines across each real mesh (its long axis and diagonals): share of their length
              that is a chain of element edges, and elements they cross, NODES=0 and NODES=1
  speed       (--speed N) an N x N raster of the largest case, NODES=1 and NODES=0: seconds and
              peak memory (the process so far)
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "tools"))

import charts  # noqa: E402
import realdata  # noqa: E402
from bench_fidelity import domain_of, picture, score  # noqa: E402
from machine import machine_line  # noqa: E402
from report import Table, add_write_option  # noqa: E402

from automesh.core import generate_mesh  # noqa: E402
from automesh.core.raster import Grid, raster_mesh  # noqa: E402
from automesh.core.remesh import QualityOptions, quality_mesh  # noqa: E402
from automesh.core.shoreline import Shoreline  # noqa: E402


def wide_islands(truth, cell: float) -> list:
    """The holes of ``truth`` at least two cells wide (a disk of one cell fits in them)."""
    holes = [shapely.Polygon(r.coords) for p in getattr(truth, "geoms", [truth]) for r in p.interiors]
    return [h for h in holes if not h.buffer(-0.999 * cell).is_empty]


def peak_mb() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    child = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, child) / 1024.0


def iou(a, b) -> float:
    return float(shapely.area(shapely.intersection(a, b)) / shapely.area(shapely.union(a, b)))


def parts_and_holes(polygon, least: float):
    """``(parts, holes)``: the parts and holes of ``polygon`` of at least ``least`` in area."""
    parts = [p for p in shapely.get_parts(polygon) if p.area >= least]
    holes = [shapely.Polygon(r) for p in shapely.get_parts(polygon) for r in p.interiors]
    return parts, [h for h in holes if h.area >= least]


def raster_table(out, columns_list, pictures) -> None:
    out("Rasters made from the real meshes (the bed linear on the human mesh's triangles at each cell centre, land "
        "5 m up outside it), meshed with the two SHOREs. The truth is the mesh's own shore, where its TIN crosses 0 "
        "(`realdata.tin_water`; compared inside the mesh's outline, beyond which the raster's land is made up), "
        "and GDAL's 0 m contour of the raster (`ContourGenerateEx`, an independent implementation of the same "
        "surface); islands and water bodies are GDAL's of at least 4 cells (the "
        "MIN_ISLAND and MIN_AREA defaults), open or meshed in the contour's NODES=0 mesh\n")
    out("| case | cells across | cell m | TIN shore: contour iou | cells iou | GDAL contour: contour iou | cells iou | "
        "islands open | water bodies | NODES=0 elements | s | NODES=1: element (cells) | elements | >= 25 deg | s |")
    out("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for label, xyz, triangles in realdata.human_meshes():
        shore = realdata.tin_water(xyz, triangles)
        outline = domain_of(xyz[:, :2], triangles)  # beyond it the raster's land is made up: not compared
        for columns in columns_list:
            values, (x0, y0, cell) = realdata.rasterised(xyz, triangles, columns)
            theirs = realdata.gdal_level_water(-values, x0, y0, cell)
            grid = Grid(values=values, x0=x0, y0=y0, dx=cell, dy=cell, crs=None)
            started = time.perf_counter()
            mesh = raster_mesh(grid)
            seconds = time.perf_counter() - started
            cells = raster_mesh(grid, shore="cells")
            domain = domain_of(mesh.nodes[:, :2], mesh.triangles)
            domains = (domain, domain_of(cells.nodes[:, :2], cells.triangles))
            ious = [iou(shapely.intersection(each, outline), shore) for each in domains]
            ious += [iou(each, theirs) for each in domains]
            parts, holes = parts_and_holes(theirs, 4 * cell * cell)
            opened = sum(not domain.covers(h.representative_point()) for h in holes)
            meshed = sum(domain.covers(p.representative_point()) for p in parts)
            element = 8 if columns > 200 else 2  # cells: coarse cells leave narrow water a few cells wide
            started = time.perf_counter()
            quality = raster_mesh(grid, quality=QualityOptions(element_size=element * cell))
            q_seconds = time.perf_counter() - started
            out(f"| {label} | {columns} | {cell:.0f} | {ious[0]:.5f} | {ious[1]:.5f} | {ious[2]:.5f} | {ious[3]:.5f} | "
                f"{opened}/{len(holes)} | {meshed}/{len(parts)} | {mesh.triangles.shape[0]:,} | {seconds:.1f} | "
                f"{element} | {quality.triangles.shape[0]:,} | {angle_share(quality)} | {q_seconds:.1f} |")
            if pictures and columns == columns_list[0]:
                picture(pictures / f"raster_{label.split()[0].lower()}.png",
                        f"{label}, raster of {cell:.0f} m cells, its 0 m contour", mesh.nodes[:, :2], mesh.triangles,
                        shore, domain, what="rastermesh NODES=0")


def estuary_table(out, pictures=None) -> None:
    out("A known smooth shoreline (`charts.estuary`: a sinuous channel 1 km wide into a round bay with a round "
        "island), its bed a metre per metre from the shore, rasterised at coarse cells; iou of the mesh against the "
        "true shoreline; NODES=1 at a fifth of the channel's width: the ring vertices on the shore, their spacing "
        "over the element size\n")
    out("| cells across the channel | cell m | contour iou | cells iou | NODES=1: contour iou | ring spacing median "
        "| min | cells: ring spacing median | min |")
    out("|---|---|---|---|---|---|---|---|---|")
    water = charts.estuary(1000.0)
    element = 200.0
    for across in (5, 10, 20, 50):
        cell = 1000.0 / across
        values, x0, y0 = charts.elevation_raster(water, cell)
        grid = Grid(values=values, x0=x0, y0=y0, dx=cell, dy=cell, crs=None)
        row = [str(across), f"{cell:.0f}"]
        for shore in ("contour", "cells"):
            mesh = raster_mesh(grid, z_is_depth=False, shore=shore)
            row.append(f"{score(mesh.nodes[:, :2], mesh.triangles, water)[0]['iou']:.5f}")
        for shore in ("contour", "cells"):
            quality = raster_mesh(grid, z_is_depth=False, shore=shore, quality=QualityOptions(element_size=element))
            if shore == "contour":
                row.append(f"{score(quality.nodes[:, :2], quality.triangles, water)[0]['iou']:.5f}")
            gaps = np.concatenate([np.hypot(*np.diff(quality.nodes[np.append(r, r[0]), :2], axis=0).T)
                                   for r in quality.rings]) / element
            row += [f"{np.median(gaps):.2f}", f"{gaps.min():.2f}"]
            if pictures and across == 10:
                picture(pictures / f"raster_estuary_{shore}.png", f"A known shoreline, {cell:.0f} m cells",
                        quality.nodes[:, :2], quality.triangles, water,
                        domain_of(quality.nodes[:, :2], quality.triangles), what=f"NODES=1, SHORE={shore}")
        out("| " + " | ".join(row) + " |")


def shoreline_table(out) -> None:
    out("The human mesh's outline given as WATER (or its complement as LAND), NODES=0\n")
    out("| case | none: iou | web | WATER: iou | web | dropped | LAND: iou | web | dropped |")
    out("|---|---|---|---|---|---|---|---|---|")
    for label, xyz, triangles in realdata.human_meshes():
        truth = domain_of(xyz[:, :2], triangles)
        land = shapely.difference(shapely.box(*shapely.bounds(truth)).buffer(1000.0), truth)
        row = [label]
        for shoreline in (None, Shoreline(water=truth), Shoreline(land=land)):
            mesh = generate_mesh(xyz, shoreline=shoreline)
            metrics, _ = score(mesh.nodes[:, :2], mesh.triangles, truth)
            row += [f"{metrics['iou']:.5f}", f"{metrics['web']:.5f}"]
            if shoreline is not None:
                row.append(str(mesh.dropped_rows.size))
        out("| " + " | ".join(row) + " |")


def crossing_lines(xyz: np.ndarray) -> list:
    """Three lines across the data: the long axis of its extent and the two diagonals (shrunk to
    the middle 80%)."""
    west, south = xyz[:, :2].min(axis=0)
    east, north = xyz[:, :2].max(axis=0)
    middle = np.array([0.5 * (west + east), 0.5 * (south + north)])
    half = 0.4 * np.array([east - west, north - south])
    ends = [([-half[0], 0.0], [half[0], 0.0]), ([-half[0], -half[1]], [half[0], half[1]]),
            ([-half[0], half[1]], [half[0], -half[1]])]
    return [np.array([middle + a, middle + b]) for a, b in ends]


def breakline_report(mesh, lines, tolerance: float) -> tuple:
    """``(share of the lines' length inside the mesh that lies on element edges, elements the
    lines cross)``."""
    triangles = shapely.polygons(mesh.nodes[mesh.triangles][:, :, :2])
    domain = domain_of(mesh.nodes[:, :2], mesh.triangles)
    tree = shapely.STRtree(triangles)
    t = mesh.triangles
    edges = np.unique(np.sort(np.vstack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0)
    segments = shapely.linestrings(mesh.nodes[edges][:, :, :2])
    edge_tree = shapely.STRtree(segments)
    inside_length = on_edges = 0.0
    crossed = 0
    for line in lines:
        geometry = shapely.intersection(shapely.LineString(line[:, :2]), domain)
        inside_length += geometry.length
        shrunk = shapely.buffer(triangles[tree.query(geometry, predicate="intersects")], -tolerance)
        with np.errstate(invalid="ignore"):  # a sliver shrunk to nothing
            crossed += int(shapely.intersects(shrunk, geometry).sum())
        hits = edge_tree.query(geometry, predicate="dwithin", distance=tolerance)
        ends = mesh.nodes[edges[hits]][:, :, :2]
        near = (shapely.distance(geometry, shapely.points(ends[:, 0])) < tolerance) & \
            (shapely.distance(geometry, shapely.points(ends[:, 1])) < tolerance)
        on_edges += float(shapely.length(segments[hits[near]]).sum())
    return on_edges / max(inside_length, 1e-12), crossed


def breakline_picture(path: Path, label: str, meshes, lines) -> None:
    """The two meshes side by side round the middle of the first line, the lines in red."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    middle = lines[1].mean(axis=0)
    half = 0.05 * float(np.hypot(*(lines[1][1] - lines[1][0])))
    fig, axes = plt.subplots(1, 2, figsize=(14, 7))
    for ax, (title, mesh) in zip(axes, meshes):
        xy = mesh.nodes[:, :2]
        near = np.abs(xy[mesh.triangles].mean(axis=1) - middle).max(axis=1) < 1.5 * half
        ax.triplot(xy[:, 0], xy[:, 1], mesh.triangles[near], linewidth=0.3, color="0.3")
        for line in lines:
            ax.plot(line[:, 0], line[:, 1], color="#e31a1c", linewidth=1.2)
        ax.set_xlim(middle[0] - half, middle[0] + half)
        ax.set_ylim(middle[1] - half, middle[1] + half)
        ax.set_aspect("equal")
        ax.set_axis_off()
        ax.set_title(f"{label}: {title}", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def breakline_table(out, pictures=None) -> None:
    out("Breaklines across the real meshes (long axis and diagonals)\n")
    out("| case | NODES=0: on element edges | elements crossed | NODES=1: on element edges | elements crossed |")
    out("|---|---|---|---|---|")
    for label, xyz, _ in realdata.human_meshes():
        lines = crossing_lines(xyz)
        tolerance = 1e-6 * float(np.ptp(xyz[:, :2], axis=0).max())
        soundings = generate_mesh(xyz, breaklines=lines)
        share0, crossed0 = breakline_report(soundings, lines, tolerance)
        plain = generate_mesh(xyz)
        edges = np.hypot(*(plain.nodes[plain.triangles[:, 0], :2] - plain.nodes[plain.triangles[:, 1], :2]).T)
        try:
            quality = quality_mesh(plain, options=QualityOptions(element_size=float(np.median(edges)) * 2),
                                   breaklines=lines)
        except ValueError as error:  # Gmsh stopped after stalling: the row says so
            out(f"| {label} | {share0:.4f} | {crossed0} | not meshed: {error} | |")
            continue
        share1, crossed1 = breakline_report(quality, lines, tolerance)
        out(f"| {label} | {share0:.4f} | {crossed0} | {share1:.4f} | {crossed1} |")
        if pictures and label.startswith("Shinnecock"):
            breakline_picture(pictures / "breaklines_shinnecock.png", label,
                              [("NODES=0, the soundings and the lines' vertices", soundings),
                               ("NODES=1, the lines embedded", quality)], lines)


def angle_share(mesh) -> str:
    return f"{100 * (mesh.quality['min_angle'] >= 25).mean():.2f}%"


def speed_table(out, size: int) -> None:
    out(f"A {size} x {size} raster ({size * size / 1e6:.0f}M cells)\n")
    label, xyz, triangles = max(realdata.human_meshes(), key=lambda case: shapely.area(
        shapely.box(*case[1][:, :2].min(axis=0), *case[1][:, :2].max(axis=0))))
    values, (x0, y0, cell) = realdata.rasterised(xyz, triangles, size)
    values = values[:size]
    grid = Grid(values=values, x0=x0, y0=y0, dx=cell, dy=cell, crs=None)
    out(f"{label}, {values.shape[0]} x {values.shape[1]} cells of {cell:.1f} m, {int((values > 0).sum()):,} wet\n")
    out("| mesh | elements | min angle | >= 25 deg | s | peak MB |")
    out("|---|---|---|---|---|---|")
    for cells in (16, 8):
        started = time.perf_counter()
        mesh = raster_mesh(grid, quality=QualityOptions(element_size=cells * cell))
        seconds = time.perf_counter() - started
        out(f"| NODES=1, element size {cells} cells ({cells * cell:.0f} m) | {mesh.triangles.shape[0]:,} | "
            f"{mesh.quality['min_angle'].min():.1f} | {angle_share(mesh)} | {seconds:.1f} | {peak_mb():.0f} |")
    for stride in (2, 1):
        started = time.perf_counter()
        mesh = raster_mesh(grid, stride=stride)
        seconds = time.perf_counter() - started
        out(f"| NODES=0, STRIDE={stride} | {mesh.triangles.shape[0]:,} | {mesh.quality['min_angle'].min():.1f} | "
            f"{angle_share(mesh)} | {seconds:.1f} | {peak_mb():.0f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pictures", type=Path, help="folder for the raster pictures")
    parser.add_argument("--columns", default="100,1500", help="raster cells across each real mesh (a list)")
    parser.add_argument("--speed", type=int, default=0, help="also mesh an N x N raster with NODES=1")
    parser.add_argument("--tables", default="raster,estuary,shoreline,breaklines")
    add_write_option(parser)
    args = parser.parse_args()
    print(machine_line())
    tables = set(args.tables.split(","))
    if "raster" in tables:
        columns = [int(c) for c in args.columns.split(",")]
        with Table("user/raster", write=args.write and columns == [100, 1500]) as out:
            raster_table(out, columns, args.pictures)
    if "estuary" in tables:
        with Table("user/raster-estuary", write=args.write) as out:
            estuary_table(out, args.pictures)
    if "shoreline" in tables:
        with Table("user/shoreline", write=args.write) as out:
            shoreline_table(out)
    if "breaklines" in tables:
        with Table("user/breaklines", write=args.write) as out:
            breakline_table(out, args.pictures)
    if args.speed:
        with Table(f"user/speed-{args.speed}", write=args.write) as out:
            speed_table(out, args.speed)


if __name__ == "__main__":
    main()
