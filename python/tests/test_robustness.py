"""Issue 13 items 3, 4, 5 and 8 as they showed in Python, each pinned: out of memory is a
MemoryError naming the size (never an abort), a progress callback's exception stops the
optimizer and reaches the caller unchanged (SystemExit and KeyboardInterrupt included), Ctrl-C
stops an optimization within one local solve, no PanicException, and messages that name the
joint or argument at fault. Every case that could abort or hang the interpreter runs in a child
process (`python -c`), so that it fails this test, not the suite."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import spacearm

A = np.array([0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0])
PUSH = np.array([0.1, 0, 0, 0, 0, 0.0])

# A robot of one link and no joint.
ONE_LINK = (
    '<robot name="lone"><link name="body"><inertial><mass value="10"/>'
    '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>'
)

POSIX = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and resource limits")


@pytest.fixture(scope="module")
def sat7():
    return spacearm.Robot.builtin("sat7")


def cube(mass):
    # Hand frame: CoM 0.25 m along the hand's z axis (0.5 m cube held at one face).
    return spacearm.Payload(mass, com=[0, 0, 0.25], inertia=[mass * 0.25 / 6] * 3)


def child(code: str, timeout: float = 60):
    """Runs `code` in a fresh interpreter; (CompletedProcess, seconds)."""
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout)
    return out, time.monotonic() - t0


def alive(out) -> str:
    """Asserts the child exited normally; its stdout."""
    assert out.returncode == 0, f"the process died ({out.returncode}): {out.stdout[-1000:]} {out.stderr[-2000:]}"
    return out.stdout


# Limits the child's address space (bytes; the first line of each child that needs it). The
# cases below ask for far more than any of these limits, so that the outcome does not depend on
# the host's memory or overcommit policy (with vm.overcommit_memory = 1 a 24 TB reservation
# would succeed and the child would then compute for ever instead of aborting).
def limit_as(nbytes: int) -> str:
    return f"import resource; resource.setrlimit(resource.RLIMIT_AS, ({nbytes}, {nbytes}))\n"


GB = 2**30


# --- item 3: out of memory is a MemoryError, never an abort -----------------------------------


@POSIX
def test_center_of_mass_batch_of_10_12_postures_is_a_memory_error():
    # (10**12, 0) takes no memory itself (a one-link robot has nq = 0); its (10**12, 3) output
    # would need 24 TB. Before: `vec![0.0; k * 3]` aborted the interpreter (exit 134).
    code = limit_as(16 * GB) + (
        "import time, numpy as np, spacearm\n"
        f"r = spacearm.Robot.from_urdf_string({ONE_LINK!r})\n"
        "t0 = time.monotonic()\n"
        "try:\n"
        "    r.center_of_mass_batch(np.empty((10**12, 0)))\n"
        "except MemoryError as e:\n"
        "    print(f'MemoryError after {time.monotonic() - t0:.3f} s:', e)\n"
        "print('then', r.center_of_mass_batch(np.empty((4, 0))).shape)\n"
    )
    out, _ = child(code)
    text = alive(out)
    print(text)
    assert text.startswith("MemoryError after"), text + out.stderr
    assert "qs" in text and "1000000000000" in text and "24000000000000 bytes" in text, text
    assert "then (4, 3)" in text, text


@POSIX
def test_ime_batch_of_10_7_postures_under_3_gb_is_a_memory_error():
    # The input (10**7, 7) float64 is 560 MB and fits under the 3 GB limit; its 6-D ellipsoid
    # outputs do not (the axes alone are 10**7 × 36 × 8 B = 2.88 GB). Before: an abort.
    code = limit_as(3 * GB) + (
        "import time, numpy as np, spacearm\n"
        "r = spacearm.Robot.builtin('sat7')\n"
        "qs = np.zeros((10**7, 7))\n"
        "qs[:] = 0.3\n"  # touch it: the input really is there
        "p = spacearm.Payload(100.0, com=[0, 0, 0.25], inertia=[4, 4, 4])\n"
        "t0 = time.monotonic()\n"
        "try:\n"
        "    r.ime_batch(qs, 'hand', p)\n"
        "except MemoryError as e:\n"
        "    print(f'MemoryError after {time.monotonic() - t0:.3f} s:', e)\n"
        "print('then', r.ime_batch(qs[:5], 'hand', p).radii.shape)\n"
    )
    out, _ = child(code)
    text = alive(out)
    print(text)
    assert text.startswith("MemoryError after"), text + out.stderr
    assert "qs" in text and "10000000 postures" in text and "bytes" in text, text
    assert "then (5, 6)" in text, text


@POSIX
def test_a_billion_starts_is_a_memory_error_quickly():
    # 10**9 starts of sat7 need over 100 GB (the starts, and a slot for each run and result).
    # Before: the allocation aborted the interpreter (or ran out of memory piecewise).
    code = limit_as(8 * GB) + (
        "import time, spacearm\n"
        "r = spacearm.Robot.builtin('sat7')\n"
        "t0 = time.monotonic()\n"
        "try:\n"
        "    spacearm.optimize_release(r, 'hand', 10.0, [0.1, 0, 0, 0, 0, 0], starts=10**9)\n"
        "except MemoryError as e:\n"
        "    print(f'MemoryError after {time.monotonic() - t0:.3f} s:', e)\n"
        "print('then', spacearm.optimize_release(r, 'hand', 10.0, [0.1, 0, 0, 0, 0, 0], starts=1).status)\n"
    )
    out, _ = child(code)
    text = alive(out)
    print(text)
    assert text.startswith("MemoryError after"), text + out.stderr
    assert "starts: " in text and "starts = 1000000000" in text and "bytes" in text, text
    assert "multistart.starts" not in text, text  # the Rust field; the argument is `starts`
    assert float(text.split()[2]) < 1.0, text
    assert "then " in text, text


# --- item 4: callbacks -----------------------------------------------------------------------


def release_call(robot, **kw):
    return spacearm.optimize_release(robot, "hand", cube(50.0), PUSH, **kw)


def capture_call(robot, **kw):
    pose = robot.frame_placement(A, "hand")
    return spacearm.optimize_capture(robot, "hand", cube(100.0), pose[:3, 3], approach=[-1, 0, 0], relative_velocity=0.05, stop_time=0.5, **kw)


# The same two calls, as source for a child process (sat7 as `r`, the callback as `cb`).
CHILD_PRELUDE = """\
import signal, sys, time
# A child started from a shell's background job inherits SIGINT ignored, and Python then keeps
# it ignored: install Python's own handler so Ctrl-C means KeyboardInterrupt here.
signal.signal(signal.SIGINT, signal.default_int_handler)
import numpy as np
import spacearm
r = spacearm.Robot.builtin('sat7')
A = np.array([0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0])
pose = r.frame_placement(A, 'hand')
cube = spacearm.Payload(100.0, com=[0, 0, 0.25], inertia=[100 * 0.25 / 6] * 3)
def release(**kw):
    return spacearm.optimize_release(r, 'hand', cube, [0.1, 0, 0, 0, 0, 0], **kw)
def capture(**kw):
    return spacearm.optimize_capture(r, 'hand', cube, pose[:3, 3], approach=[-1, 0, 0], relative_velocity=0.05, stop_time=0.5, **kw)
"""

KINDS = ["release", "capture"]


@pytest.mark.parametrize("kind", KINDS)
def test_sys_exit_in_progress_reaches_the_caller_and_finally_runs(kind):
    # Before: the callback's SystemExit was printed (PyErr_Print), which ends the interpreter
    # on the spot: exit status 4 but the caller's `finally` never ran.
    code = CHILD_PRELUDE + (
        "def cb(finished, total):\n"
        "    sys.exit(4)\n"
        "try:\n"
        f"    {kind}(starts=6, progress=cb)\n"
        "    print('returned', flush=True)\n"
        "finally:\n"
        "    print('finally ran', flush=True)\n"
    )
    out, _ = child(code)
    assert out.returncode == 4, (out.returncode, out.stdout, out.stderr[-2000:])
    assert out.stdout == "finally ran\n", out.stdout
    assert "Traceback" not in out.stderr, out.stderr


@pytest.mark.parametrize("kind", KINDS)
def test_a_raising_callback_is_called_no_more_and_its_exception_reaches_the_caller(sat7, kind):
    # Before: the exception was printed and the callback called again after every local solve;
    # the run finished as if nothing happened.
    #
    # The first call holds the GIL (a pure-Python wait, the switch interval above it) for
    # 0.4 s before it raises, so that another worker finishing a local solve meanwhile waits
    # for the GIL: it must see the cancellation once it has the GIL, not call again.
    err = ValueError("stop here")
    calls = []
    raised_at = []

    def cb(finished, total):
        calls.append(time.perf_counter())
        if len(calls) == 1:
            t = time.perf_counter()
            while time.perf_counter() - t < 0.4:
                pass
            raised_at.append(time.perf_counter())
        raise err

    call = release_call if kind == "release" else capture_call
    old = sys.getswitchinterval()
    sys.setswitchinterval(2.0)
    try:
        with pytest.raises(ValueError) as e:
            call(sat7, starts=12, seed=5, progress=cb)
    finally:
        sys.setswitchinterval(old)
    assert e.value is err
    after = [t for t in calls if t > raised_at[0]]
    assert not after, f"called {len(after)} more times after it raised"
    assert len(calls) == 1


@pytest.mark.parametrize("kind", KINDS)
def test_keyboard_interrupt_raised_in_progress_reaches_the_caller(kind):
    # Before: printed and swallowed; the run went on and returned a result.
    code = CHILD_PRELUDE + (
        "calls = []\n"
        "def cb(finished, total):\n"
        "    calls.append(finished)\n"
        "    raise KeyboardInterrupt('from the callback')\n"
        "try:\n"
        f"    {kind}(starts=6, progress=cb)\n"
        "    print('returned', flush=True)\n"
        "except KeyboardInterrupt as e:\n"
        "    print('KeyboardInterrupt:', e, 'calls:', len(calls), flush=True)\n"
    )
    out, _ = child(code)
    text = alive(out)
    assert text == "KeyboardInterrupt: from the callback calls: 1\n", text + out.stderr


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("progress", [5, "bar", [1]])
def test_a_progress_that_is_not_callable_is_a_type_error(sat7, kind, progress):
    call = release_call if kind == "release" else capture_call
    with pytest.raises(TypeError, match="progress"):
        call(sat7, starts=1, progress=progress)


@POSIX
def test_ctrl_c_stops_an_optimization_within_one_local_solve():
    # Before: Ctrl-C during optimize_capture(starts=3000) was honoured only after 9.5 s, at the
    # end of the run, whose result was lost. The run must outlast the 1.5 s before the signal on
    # any machine (3000 starts took 1.48 s once the optimizer had become faster): runs of 30000
    # starts (~15 s each here) in a loop, so a signal honoured only at the end of a run fails the
    # latency bound, and no machine finishes first.
    code = CHILD_PRELUDE + (
        "print('ready', flush=True)\n"
        "t0 = time.time()\n"
        "try:\n"
        "    while True:\n"
        "        capture(starts=30000, seed=2)\n"
        "        print(f'completed after {time.time() - t0:.2f} s', flush=True)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', repr(time.time()), flush=True)\n"
        "res = capture(start=A, starts=2)\n"
        "print('second call', res.status, flush=True)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline() == "ready\n"
        time.sleep(1.5)
        sent = time.time()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 0, (p.returncode, out, err[-2000:])
    # Runs that completed before the signal (a fast machine) print "completed" lines first.
    lines = [line for line in out.splitlines() if not line.startswith("completed after ")]
    assert lines and lines[0].startswith("interrupted"), out + err
    latency = float(lines[0].split()[1]) - sent
    print(f"Ctrl-C to KeyboardInterrupt: {latency:.3f} s")
    assert latency < 2.0, f"KeyboardInterrupt {latency:.2f} s after the signal"
    assert lines[1].startswith("second call ") and lines[1].split()[2] in ("Optimal", "MaxIterations"), out


# --- item 5: no PanicException -----------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_no_starts_and_no_start_is_a_value_error_not_a_panic(sat7, kind):
    # Before: pyo3_runtime.PanicException (index out of bounds in multistart.rs), a
    # BaseException that `except Exception` does not catch.
    call = release_call if kind == "release" else capture_call
    try:
        call(sat7, starts=0)
    except Exception as e:  # noqa: BLE001 (a PanicException would pass by)
        assert isinstance(e, ValueError), repr(e)
        assert "starts is 0" in str(e) and "start posture" in str(e), str(e)
    else:
        pytest.fail("starts=0 without start was accepted")
    # With a start posture, zero random starts is fine.
    assert call(sat7, starts=0, start=A).starts == 1


# --- item 8: messages that name what is wrong ----------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("joint, value", [(1, 3.5), (6, -3.2)])
def test_a_start_outside_the_joint_limits_names_the_joint_and_its_limits(sat7, kind, joint, value):
    # Before: the start was clamped into the limits silently.
    start = A.copy()
    start[joint] = value
    call = release_call if kind == "release" else capture_call
    with pytest.raises(ValueError) as e:
        call(sat7, start=start, starts=1)
    msg = str(e.value)
    name = sat7.joint_names[joint]
    assert name == f"joint{joint + 1}"
    assert msg.startswith("start: ") and f'"{name}"' in msg and str(value) in msg, msg
    assert "[-3, 3]" in msg or "[-3.0, 3.0]" in msg, msg


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("orientation", [3 * np.eye(3), np.diag([1.0, 1.0, -1.0]), np.ones((3, 3))])
def test_a_grasp_orientation_that_is_not_a_rotation_says_so(sat7, kind, orientation):
    # Before: "... 27 (must be finite and > 0)" for 3·I, which does not say what is wrong.
    pose = sat7.frame_placement(A, "hand")
    kw = dict(grasp_orientation=orientation, start=A, starts=1)
    with pytest.raises(ValueError) as e:
        if kind == "release":
            release_call(sat7, grasp_position=pose[:3, 3], **kw)
        else:
            capture_call(sat7, **kw)
    msg = str(e.value)
    assert "grasp_orientation" in msg and "not a rotation matrix" in msg, msg
    assert "det R = " in msg, msg
    # A proper rotation is accepted.
    capture_call(sat7, grasp_orientation=pose[:3, :3], start=A, starts=1)


def test_a_zero_in_explicit_torque_limits_names_torque_limits(sat7):
    # Before: "the effort limit 0 in the model" for a limit the caller gave.
    limits = [100.0, 0.0, 100.0, 100.0, 100.0, 100.0, 100.0]
    calls = {
        "optimize_release": lambda: release_call(sat7, torque_limits=limits, start=A, starts=1),
        "optimize_capture": lambda: capture_call(sat7, torque_limits=limits, start=A, starts=1),
        "ime": lambda: sat7.ime(A, "hand", cube(10.0), torque_limits=limits),
        "dme": lambda: sat7.dme(A, "hand", torque_limits=limits),
        "ime_batch": lambda: sat7.ime_batch(A[None, :], "hand", cube(10.0), torque_limits=limits),
    }
    for what, call in calls.items():
        with pytest.raises(ValueError) as e:
            call()
        msg = str(e.value)
        assert "torque_limits" in msg and "[1]" in msg and "'joint2'" in msg, f"{what}: {msg}"
        assert "in the model" not in msg, f"{what}: {msg}"
