"""Progress on stderr (dodgeshade/progress.py): a plain line every few seconds outside a
terminal and one at the end, a bar in one, nothing when quiet; and the heartbeat, which keeps
plain lines coming through a step that counts nothing for minutes, and stops with the run.
No wall clock is asserted: a fake clock says how much time has passed, and the heartbeat's own
thread is only waited for (up to a generous bound) to do what it must."""

import io
import threading
import time

import pytest

from dodgeshade.progress import Progress

WAIT = 10.0  # seconds to wait for the heartbeat's thread before calling it stopped; never reached when it works


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


class Terminal(io.StringIO):
    def isatty(self):
        return True


# --- progress ---------------------------------------------------------------------------------


def test_plain_progress_prints_a_line_every_few_seconds_and_at_the_end():
    clock, stream = FakeClock(), io.StringIO()
    progress = Progress("render", 100, stream=stream, every=5.0, clock=clock)
    for done in range(1, 101):
        clock.now += 0.25  # 4 frames/s: 25 s in all
        progress.update(done)
    progress.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 5  # at 5, 10, 15, 20 and 25 s; the closing line would repeat the last
    assert lines[0] == "render: 20/100 frames (20%), 4.0 frames/s, 00:05 elapsed, 00:20 to go"
    assert lines[-1] == "render: 100/100 frames (100%), 4.0 frames/s, 00:25 elapsed, 00:00 to go"
    assert "\r" not in stream.getvalue()


def test_the_closing_line_is_not_a_repeat():
    clock, stream = FakeClock(), io.StringIO()
    progress = Progress("render", 10, stream=stream, every=5.0, clock=clock)
    clock.now += 6.0
    progress.update(10)  # a line, as 5 s have passed; it already says everything
    clock.now += 0.5
    progress.close()
    assert stream.getvalue().splitlines() == ["render: 10/10 frames (100%), 1.7 frames/s, 00:06 elapsed, 00:00 to go"]
    short = io.StringIO()
    progress = Progress("render", 10, stream=short, every=5.0, clock=clock)
    clock.now += 2.0
    progress.update(10)  # too soon for a line: the closing line says it
    progress.close()
    assert short.getvalue().splitlines() == ["render: 10/10 frames (100%), 5.0 frames/s, 00:02 elapsed, 00:00 to go"]


def test_a_failed_run_gets_no_closing_line():
    stream = io.StringIO()
    with pytest.raises(ValueError):
        with Progress("render", 10, stream=stream) as progress:
            progress.update(3)
            raise ValueError
    assert stream.getvalue() == ""


def test_resumed_frames_count_in_the_total_but_not_in_the_rate():
    clock, stream = FakeClock(), io.StringIO()
    progress = Progress("render", 100, stream=stream, initial=60, clock=clock)
    clock.now += 10.0
    progress.update(80)
    progress.close()
    last = stream.getvalue().splitlines()[-1]
    assert last.startswith("render: 80/100 frames (80%), 2.0 frames/s, 00:10 elapsed, 00:10")


def test_slow_steps_show_seconds_per_step_and_what_is_being_done():
    clock, stream = FakeClock(), io.StringIO()
    progress = Progress("bench", 4, unit="sections", stream=stream, every=0.0, clock=clock)
    clock.now += 30.0
    progress.describe("section render, case osmesa")
    clock.now += 30.0
    progress.update(1)
    lines = stream.getvalue().splitlines()
    assert lines[0].endswith("; section render, case osmesa") and lines[0].startswith("bench: 0/4 sections (0%), ?")
    assert lines[1].startswith("bench: 1/4 sections (25%), 60.0 s per section, 01:00 elapsed, 03:00 to go")


def test_quiet_progress_prints_nothing_and_a_terminal_gets_a_bar():
    stream = Terminal()
    quiet = Progress("render", 10, stream=stream, quiet=True)
    quiet.update(10)
    quiet.close()
    assert stream.getvalue() == ""
    bar = Progress("render", 10, stream=stream)
    bar.update(5)
    bar.close()
    text = stream.getvalue()
    assert "\r" in text and "5/10 frames" in text and "frames/s" in text


def test_bench_cases_are_announced_while_they_run():
    from dodgeshade.bench.timing import cases_announced_to, interleaved

    heard = []
    with cases_announced_to(heard.append):
        interleaved({"a": lambda: None, "b": lambda: None}, 2, {"a": 1, "b": 1})
    interleaved({"c": lambda: None}, 1, {"c": 1})  # nobody listening: nothing heard
    assert heard == ["a, round 1 of 2", "b, round 1 of 2", "a, round 2 of 2", "b, round 2 of 2"]


def _lines(stream) -> list[str]:
    return stream.getvalue().splitlines()


def _wait_for(condition) -> bool:
    deadline = time.monotonic() + WAIT
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.005)
    return condition()


def test_the_heartbeat_prints_while_nothing_is_counted():
    clock, stream = FakeClock(), io.StringIO()
    progress = Progress("bench", 4, unit="sections", stream=stream, every=0.01, clock=clock, heartbeat=True)
    try:
        progress.describe("section render")  # too soon for a line: 0 s have passed
        assert _lines(stream) == []
        clock.now += 61.0  # a step that lasts a minute and counts nothing
        assert _wait_for(lambda: len(_lines(stream)) >= 1), "no line came while the step went on"
        assert _lines(stream)[0].startswith("bench: 0/4 sections (0%), ? sections/s, 01:01 elapsed")
        assert _lines(stream)[0].endswith("; section render")
        clock.now += 61.0
        assert _wait_for(lambda: len(_lines(stream)) >= 2), "the heartbeat beat once only"
    finally:
        progress.close()


def test_the_heartbeat_waits_for_its_interval_on_the_runs_clock():
    """A beat comes only when `every` has passed since the last line on the run's clock: with the
    clock standing still, the thread's many wake-ups print nothing."""
    clock, stream = FakeClock(), io.StringIO()
    progress = Progress("bench", 4, unit="sections", stream=stream, every=0.01, clock=clock, heartbeat=True)
    try:
        time.sleep(0.2)  # some twenty wake-ups of the thread
        assert _lines(stream) == []
        clock.now += 0.011
        assert _wait_for(lambda: len(_lines(stream)) == 1)
    finally:
        progress.close()


def test_the_heartbeat_stops_with_the_run_and_only_plain_output_has_one():
    before = set(threading.enumerate())
    clock, stream = FakeClock(), io.StringIO()
    progress = Progress("bench", 4, unit="sections", stream=stream, every=0.01, clock=clock, heartbeat=True)
    beating = set(threading.enumerate()) - before
    assert len(beating) == 1
    progress.close(failed=True)
    assert _wait_for(lambda: not any(t.is_alive() for t in beating)), "the heartbeat outlived the run"
    clock.now += 100.0
    time.sleep(0.05)
    assert _lines(stream) == [], "a line after a failed run's close (its error is what follows)"
    for quiet, stream in ((True, io.StringIO()), (False, Terminal())):
        count = threading.active_count()
        other = Progress("bench", 4, stream=stream, quiet=quiet, heartbeat=True, every=0.01, clock=clock)
        assert threading.active_count() == count, "a heartbeat thread where no plain line is drawn"
        other.close()
    count = threading.active_count()
    plain = Progress("render", 4, stream=io.StringIO(), every=0.01, clock=clock)
    assert threading.active_count() == count, "a thread without heartbeat"
    plain.close()


class Closed(io.StringIO):
    def isatty(self):
        raise ValueError("I/O operation on closed file")


def test_what_is_a_terminal():
    from dodgeshade.progress import is_terminal

    assert is_terminal(Terminal()) and not is_terminal(io.StringIO())
    assert not is_terminal(object()) and not is_terminal(Closed())  # no isatty, or a closed stream


def test_counting_by_steps_units_and_an_empty_total():
    clock, stream = FakeClock(), io.StringIO()
    progress = Progress("batch", 3, unit=" ", stream=stream, every=0.0, clock=clock)  # a blank unit: "items"
    clock.now += 2.0
    progress.advance()
    progress.advance(5)  # never past the total
    assert _lines(stream) == [
        "batch: 1/3 items (33%), 2.0 s per item, 00:02 elapsed, 00:04 to go",
        "batch: 3/3 items (100%), 1.5 items/s, 00:02 elapsed, 00:00 to go",
    ]
    none = io.StringIO()
    empty = Progress("batch", 0, unit="jobs", stream=none, clock=clock)
    empty.close()
    empty.close()  # twice: one line
    assert _lines(none) == ["batch: 0/0 jobs (100%), ? jobs/s, 00:00 elapsed, ? to go"]


def test_a_terminal_bar_shows_what_is_being_done_and_ends_with_the_count():
    stream = Terminal()
    with Progress("bench", 4, unit="sections", stream=stream) as bar:
        bar.describe("section sim")
        bar.update(2)
    text = stream.getvalue()
    assert "section sim" in text and "2/4 sections" in text and text.rstrip().endswith("]")


def test_a_reporter_makes_the_progress_its_caller_asks_for():
    from dodgeshade.progress import reporter

    clock, stream = FakeClock(), io.StringIO()
    make = reporter("verify", unit="ticks", stream=stream, clock=clock)
    progress = make(10, initial=4)
    assert (progress.label, progress.total, progress.initial, progress.unit) == ("verify", 10, 4, "ticks")
    progress.close()
    assert _lines(stream) == ["verify: 4/10 ticks (40%), ? ticks/s, 00:00 elapsed, ? to go"]
    quiet = reporter("verify", quiet=True, stream=stream)(3)
    assert quiet.mode == "off"


def test_a_bar_draws_each_update_and_its_last_state_stays():
    stream = Terminal()
    bar = Progress("bench", 4, unit="sections", stream=stream, initial=1)
    assert "bench: " in stream.getvalue() and "1/4 sections" in stream.getvalue()
    assert "0/4" not in stream.getvalue()  # the resumed count from the first draw
    bar.update(3)
    assert "3/4 sections" in stream.getvalue().rpartition("\r")[2]  # drawn now, not at the end
    bar.close()
    text = stream.getvalue()
    assert text.endswith("\n") and "3/4 sections" in text.rstrip("\n").rpartition("\r")[2]  # left on screen


def test_a_line_is_due_once_the_interval_has_passed_exactly():
    clock, stream = FakeClock(), io.StringIO()
    progress = Progress("bench", 4, stream=stream, every=0.0, clock=clock)
    progress.describe("now")  # 0 s since the start, an interval of 0 s: due
    progress.update(1)
    assert len(_lines(stream)) == 2


def test_a_closed_progress_stays_closed():
    clock, stream = FakeClock(), io.StringIO()
    before = set(threading.enumerate())
    progress = Progress("render", 4, stream=stream, clock=clock, heartbeat=True, every=0.01)
    (thread,) = set(threading.enumerate()) - before
    assert thread.daemon  # a heartbeat never keeps the program alive
    progress.close(failed=True)
    progress.close()  # a second close (the context manager's, after a failure) adds no line
    assert _lines(stream) == []


def test_the_defaults():
    import sys

    from dodgeshade.progress import reporter

    default = Progress("render", 1, quiet=True)
    assert default.stream is sys.stderr
    default.close()
    made = reporter("render")(5)
    assert (made.unit, made.initial, made.mode) == ("frames", 0, "plain" if not sys.stderr.isatty() else "bar")
    made.close()
