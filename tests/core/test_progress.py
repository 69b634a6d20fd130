"""The core's progress and cancellation: long calls that cannot report are watched, and every
stage of a quality mesh with a detailed shoreline reports as it goes and can be cancelled."""

import time

import numpy as np
import pytest
import shapely

from automesh.core.progress import HEARTBEAT, Cancelled, Progress
from automesh.core.units import area_text


def test_a_long_call_is_watched_and_a_cancel_stops_the_wait_at_once():
    reports, cancel = [], {"now": False}
    progress = Progress(lambda fraction, message: reports.append(fraction), lambda: cancel["now"])
    assert progress.during(lambda x: time.sleep(3 * HEARTBEAT) or x + 1, 1) == 2
    assert len(reports) >= 2 and reports == sorted(reports) and reports[-1] < 1.0, "it creeps, never past its end"
    cancel["now"] = True
    started = time.perf_counter()
    with pytest.raises(Cancelled):
        progress.during(time.sleep, 20 * HEARTBEAT)
    assert time.perf_counter() - started < 3 * HEARTBEAT


def test_the_size_function_of_a_detailed_shore_reports_its_stages_and_cancels_between_them():
    from automesh.core.remesh.sizing import size_field

    # A bay whose shore has 20,000 vertices of noise, as a national coastline has.
    angle = np.linspace(0, 2 * np.pi, 20_000, endpoint=False)
    radius = 1000.0 + 0.05 * np.random.default_rng(1).standard_normal(angle.size)
    domain = shapely.Polygon(np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]))
    assert domain.is_valid
    reports = []
    progress = Progress(lambda fraction, message: reports.append(fraction))
    size_field(domain, element_size=50.0, min_size=10.0, max_size=500.0, progress=progress)
    assert len(reports) >= 6 and reports == sorted(reports) and reports[-1] == 1.0
    calls = {"n": 0}

    def cancel_on_the_third_look():
        calls["n"] += 1
        return calls["n"] >= 3

    with pytest.raises(Cancelled):
        size_field(domain, element_size=50.0, min_size=10.0, max_size=500.0,
                   progress=Progress(None, cancel_on_the_third_look))


@pytest.mark.parametrize("m2, text", [(830.4, "830 m2"), (999_999.0, "999,999 m2"), (4.6e6, "4.6 km2"),
                                      (12.34e6, "12.3 km2"), (1_091_081_663.0, "1,091 km2")])
def test_areas_in_the_log_are_m2_up_to_a_square_kilometre_and_km2_above(m2, text):
    assert area_text(m2) == text
