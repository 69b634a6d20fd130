"""Numbers as the log writes them: areas in m2 up to a square kilometre, in km2 above, rounded
to what a reader compares."""

from __future__ import annotations


def area_text(m2: float) -> str:
    """``"830 m2"``, ``"4.6 km2"``, ``"1,091 km2"``: an area in m2 as a log line gives it."""
    if abs(m2) < 1e6:
        return f"{m2:,.0f} m2"
    km2 = m2 / 1e6
    return f"{km2:,.0f} km2" if abs(km2) >= 100 else f"{km2:.3g} km2"
