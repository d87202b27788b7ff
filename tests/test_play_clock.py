"""The play window's fixed-step clock: whole ticks at tick_rate per wall second, no drift,
stalls capped and counted."""

import pytest

from dodgeshade.play.clock import NS, FixedStepClock


def run(clock, times_ns):
    return [clock.due(t) for t in times_ns]


def test_ticks_fall_due_at_the_tick_rate():
    clock = FixedStepClock(60)
    clock.start(1_000)
    assert clock.due(1_000) == 0
    assert clock.due(1_000 + NS // 60 - 1) == 0  # just short of the first tick
    assert clock.due(1_000 + -(-NS // 60)) == 1
    # Polled irregularly, one second still makes exactly 60 ticks.
    times = [1_000 + NS * k // 37 for k in range(1, 38)]
    assert 1 + sum(run(clock, times)) == 60


def test_no_drift_at_a_rate_that_does_not_divide_a_second():
    clock = FixedStepClock(7, max_catch_up=10**9)
    clock.start(0)
    total = sum(clock.due(k * 1_000_003) for k in range(1, 1_000_001))  # ~1000 s in odd steps
    assert total == 1_000_003 * 1_000_000 * 7 // NS


def test_next_due_is_the_first_instant_a_tick_is_owed():
    clock = FixedStepClock(7)
    clock.start(5)
    for _ in range(20):
        t = clock.next_due_ns()
        assert clock.due(t - 1) == 0
        assert clock.due(t) == 1


def test_a_stall_is_capped_and_the_rest_dropped():
    clock = FixedStepClock(60, max_catch_up=15)
    clock.start(0)
    assert clock.due(NS) == 15  # a one-second stall: 60 owed, 15 stepped
    assert clock.dropped == 45
    # The cadence restarts from the stall: the next tick is one step later, not 45 ticks of catch-up.
    assert clock.due(NS + NS // 120) == 0
    assert clock.due(NS + -(-NS // 60)) == 1
    assert clock.dropped == 45


def test_default_cap_is_a_quarter_second():
    clock = FixedStepClock(60)
    clock.start(0)
    assert clock.due(10 * NS) == 15


def test_unstarted_clock_refuses():
    with pytest.raises(RuntimeError):
        FixedStepClock(60).due(0)
    with pytest.raises(ValueError):
        FixedStepClock(0)


def test_the_due_log_holds_the_instant_each_tick_handed_out_fell_due():
    clock = FixedStepClock(60, max_catch_up=3)
    clock.due_log = []
    clock.start(0)
    step = -(-NS // 60)  # the first instant tick 1 is owed
    assert clock.due(2 * step) == 2
    assert clock.due_log == [step, -(-2 * NS // 60)]
    # A stall: 10 ticks owed, 3 handed out, each logged at its instant in the old schedule.
    assert clock.due(12 * step) == 3
    assert clock.due_log[2:] == [-(-k * NS // 60) for k in (3, 4, 5)]
    assert clock.dropped == 7
