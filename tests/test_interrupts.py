"""A Ctrl-C that lands inside a ctypes callback (PyOpenGL 4's GL debug callback, called by Mesa
during GL calls) is not lost (dodgeshade/interrupts.py). The signal is sent from inside a
callback that libc's qsort calls, so it lands there every time. Each case runs in a child
process: a stray KeyboardInterrupt would otherwise end pytest itself."""

import json
import subprocess
import sys

import pytest
from conftest import CONFIGS, ROOT
from processes import default_sigint

# SIGINT sent to this process where Python raises the KeyboardInterrupt inside ctypes:
# interrupt_inside_a_callback(), in a callback that libc's qsort calls (ctypes prints the
# exception and drops it); interrupt_inside_a_conversion(), while ctypes converts an argument
# of libc's abs (ctypes raises ArgumentError instead).
SWALLOW = """
import ctypes, os, signal
LIBC = ctypes.CDLL(None)
COMPARE = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int))

def interrupt_inside_a_callback():
    sent = []
    def compare(a, b):
        if not sent:
            sent.append(True)
            os.kill(os.getpid(), signal.SIGINT)
        return a[0] - b[0]
    values = (ctypes.c_int * 8)(*range(8, 0, -1))
    LIBC.qsort(values, 8, ctypes.sizeof(ctypes.c_int), COMPARE(compare))

class Interrupting:
    @classmethod
    def from_param(cls, value):
        os.kill(os.getpid(), signal.SIGINT)
        return ctypes.c_int(value)

def interrupt_inside_a_conversion():
    LIBC.abs.argtypes = [Interrupting]
    LIBC.abs(-3)
"""


def run_child(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", SWALLOW + code],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=default_sigint,
    )


def test_without_the_guard_a_ctrl_c_in_a_callback_is_lost_and_with_it_check_raises():
    code = """
import json, signal, sys
from dodgeshade.interrupts import InterruptGuard

seen = {}
try:
    interrupt_inside_a_callback()
    seen["bare"] = "lost"
except KeyboardInterrupt:
    seen["bare"] = "raised"
guard = InterruptGuard().start()
try:
    interrupt_inside_a_callback()
    guard.check()
    seen["guarded"] = "lost"
except KeyboardInterrupt:
    seen["guarded"] = "raised"
guard.stop()
try:
    interrupt_inside_a_conversion()
except KeyboardInterrupt:
    seen["conversion"] = "raised"
except ctypes.ArgumentError as error:
    seen["conversion"] = str(error)
seen["restored"] = signal.getsignal(signal.SIGINT) is signal.default_int_handler
seen["restored"] &= sys.unraisablehook is sys.__unraisablehook__
print(json.dumps(seen))
"""
    done = run_child(code)
    assert done.returncode == 0, done.stderr
    # The premises: Python itself drops it in a callback, and hides it in an argument's
    # conversion. With the guard it is raised again, and not printed.
    assert json.loads(done.stdout) == {
        "bare": "lost",
        "guarded": "raised",
        "conversion": "argument 1: KeyboardInterrupt: ",
        "restored": True,
    }
    assert done.stderr.count("Exception ignored on calling ctypes callback function") == 1  # the bare one only


@pytest.mark.parametrize("where", ["callback", "conversion"])
def test_a_render_stops_at_the_frame_in_which_ctypes_hid_ctrl_c(where):
    """render_shard (what `render` and every worker run) with the interrupt landing inside
    ctypes as frame 3 renders: it raises KeyboardInterrupt at frame 3 (the conversion, which
    fails the GL call) or before frame 4 (the callback, after which the frame completes),
    instead of rendering all 12 or ending in ctypes.ArgumentError, an internal error."""
    code = f"""
import json
from dodgeshade.render.platform import select_platform
select_platform("osmesa")
from dodgeshade.render.gl_renderer import GLRenderer
from dodgeshade.runs.render import plan_run
from dodgeshade.runs.shard import render_shard
from dodgeshade.runs.spec import RenderSpec, RunOptions

drawn = []
draw = GLRenderer.render

def render(self, frame, **kwargs):
    out = draw(self, frame, **kwargs)
    drawn.append(frame.index)
    if frame.index == 3:
        interrupt_inside_a_{where}()
    return out

GLRenderer.render = render
spec = RenderSpec.load({str(CONFIGS / "tiny.toml")!r}, size=(32, 24), platform="osmesa")
job = plan_run(spec, RunOptions(out="unused")).job
try:
    render_shard(job, list(range(12)), collect=True)
    outcome = "completed"
except KeyboardInterrupt:
    outcome = "interrupted"
print(json.dumps([outcome, drawn]))
"""
    done = run_child(code)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == ["interrupted", [0, 1, 2, 3]]
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr


def test_any_command_interrupted_inside_ctypes_exits_130_and_not_as_a_bug():
    """The command line's own guard: a command whose KeyboardInterrupt ctypes turned into
    ctypes.ArgumentError ends as interrupted (exit 130, "interrupted."), never as an internal
    error (exit 3)."""
    code = f"""
import sys
import dodgeshade.runs.simulation as simulate

def interrupted(*args, **kwargs):
    interrupt_inside_a_conversion()

simulate.simulate = interrupted
from dodgeshade.cli import main
sys.argv = ["dodgeshade", "simulate", {str(CONFIGS / "tiny.toml")!r}, "--ticks", "5"]
main()
"""
    done = run_child(code)
    assert done.returncode == 130 and done.stderr == "interrupted.\n", done.stderr
