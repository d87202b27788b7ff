"""The bench's Ctrl-C latency and play pacing sections run and report every case; nothing here
asserts a time (the figures are the bench's, docs/speed.md). The play section's run under a
display is in test_play_window.py, which has one."""

import dodgeshade.bench.interrupt as interrupt
import dodgeshade.bench.play as play
from dodgeshade.bench.report import SECTIONS


def test_both_sections_are_in_the_bench():
    assert SECTIONS["interrupt"][1:] == ("bench_interrupt", "interrupt_table")
    assert SECTIONS["play"][1:] == ("bench_play", "play_table")


def test_the_interrupt_section_interrupts_every_round_cleanly(monkeypatch):
    monkeypatch.setattr(interrupt, "CASES", {"serial, 64x48": ("--size", "64x48")})
    monkeypatch.setattr(interrupt, "ROUNDS", {True: 2})
    result = interrupt.bench_interrupt(True)
    case = result["cases"]["serial, 64x48"]
    assert result["rounds"] == 2 and len(case["latency_ms"]) == 2 and len(case["message_ms"]) == 2
    assert case["every_exit_130"] and case["every_manifest_interrupted"]
    assert case["min_ms"] <= case["median_ms"] <= case["max_ms"]
    rows = interrupt.interrupt_table(result)
    assert rows[0].startswith("Ctrl-C latency:") and any(
        r.startswith("| serial, 64x48 |") and r.endswith("| yes |") for r in rows
    )


def test_the_play_section_without_a_display_says_so(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setattr(play, "xvfb_path", lambda: None)
    result = play.bench_play(True)
    assert result == {"error": "needs an X display (DISPLAY) or Xvfb (Debian: apt-get install xvfb)"}
    assert play.play_table(result) == [f"Play frame pacing: not measured, {result['error']}."]
