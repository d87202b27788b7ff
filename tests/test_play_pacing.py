"""The pacing record of `play --pacing` and what is read from it: ticks stepped before their
time, ticks stepped while a frame was in flight, the bench's figures. Hand-made records."""

import pytest

from dodgeshade.play.clock import NS
from dodgeshade.play.pacing import PacingLog, early_ticks, pacing_figures, ticks_in_flight

MS = 1_000_000


def steady(ticks: int, late_ns: int = 0) -> PacingLog:
    """Ticks at 60 a second, each stepped `late_ns` after it fell due; a frame every 6 ticks."""
    log = PacingLog(60)
    for k in range(1, ticks + 1):
        due = -(-k * NS // 60)
        log.ticks.append((due, due + late_ns))
    for k in range(6, ticks + 1, 6):
        asked = log.ticks[k - 6][1]
        log.frames.append((k - 6, asked, asked + 90 * MS))
    return log


def test_a_loop_on_time_has_no_early_tick_and_one_faster_than_real_time_has():
    assert early_ticks(steady(120)) == []
    assert early_ticks(steady(120, late_ns=5 * MS)) == []
    fast = PacingLog(60, [(k * NS // 120, k * NS // 120) for k in range(1, 121)])  # 120 ticks a second
    assert early_ticks(fast) == list(range(1, 121))  # tick k at k/120 s, due at k/60 s
    one_early = steady(60)
    one_early.ticks[29] = (one_early.ticks[29][0], one_early.ticks[29][0] - 1)  # tick 30, 1 ns early
    assert early_ticks(one_early) == [30]


def test_ticks_stepped_while_a_frame_is_in_flight_are_counted():
    log = steady(60)
    assert ticks_in_flight(log) > 0
    waiting = PacingLog(60, log.ticks, [(t, a, a + 1) for t, a, _ in log.frames])  # frames back at once
    assert ticks_in_flight(waiting) == 0


def test_the_figures_of_a_session():
    figures = pacing_figures(steady(120, late_ns=2 * MS))
    assert figures["ticks"] == 120 and figures["dropped"] == 0
    assert figures["tick_late_ms"] == {"median": 2.0, "p90": 2.0, "max": 2.0}
    assert figures["frame_interval_ms"]["median"] == pytest.approx(100.0, abs=0.01)  # 6 ticks apart
    assert figures["frames_per_s"] == pytest.approx(10.0, rel=1e-3)
    empty = pacing_figures(PacingLog(60))
    assert empty["tick_late_ms"] is None and empty["frame_interval_ms"] is None and empty["frames_per_s"] is None


def test_the_record_round_trips_through_its_json():
    log = steady(30, late_ns=MS)
    log.dropped = 4
    assert PacingLog.from_json(log.as_json()) == log
