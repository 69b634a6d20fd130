"""Numbers as the log writes them: areas in m2 up to a square kilometre, in km2 above, rounded
to what a reader compares; a count of places with their area and where the largest is."""

from __future__ import annotations

from typing import Sequence, Tuple


def area_text(m2: float) -> str:
    """``"830 m2"``, ``"4.6 km2"``, ``"1,091 km2"``: an area in m2 as a log line gives it."""
    if abs(m2) < 1e6:
        return f"{m2:,.0f} m2"
    km2 = m2 / 1e6
    return f"{km2:,.0f} km2" if abs(km2) >= 100 else f"{km2:.3g} km2"


def places_text(kind: str, plural: str, areas: Sequence[float], places: Sequence[Tuple[float, float]],
                why: str) -> str:
    """``"3 islands smaller than 4 elements meshed over (1.2 km2 in all; the largest, 830 m2, at
    x, y)"``: ``areas`` (m2) and ``places`` (x, y) of ``kind`` things, and ``why`` they are named."""
    largest = max(range(len(areas)), key=lambda k: areas[k])
    x, y = places[largest]
    return (f"{len(areas)} {kind if len(areas) == 1 else plural} {why} ({area_text(sum(areas))} in all; the largest, "
            f"{area_text(areas[largest])}, at {x:.0f}, {y:.0f})")
