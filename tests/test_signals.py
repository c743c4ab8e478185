"""Signals: SIGHUP like SIGINT/SIGTERM, the pending flag, and a kernel stopped within ~1 s."""

from __future__ import annotations

import os
import queue
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from muarc.signals import (
    HANDLED_SIGNALS,
    Interrupted,
    catch_signals,
    interrupt_pending,
    raise_if_interrupted,
    signals_blocked,
)

POSIX = pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals only")

# a 200 s run at 1 kHz with 1000 sub-steps per sample: about 20 s of kernel on a 2024
# laptop core (10 s simulated take 1.0 s), so a SIGTERM honoured only when the kernel ends
# would keep the child alive for >= 10 s; chunked, it stops at the next chunk (~0.2 s).
# The parent imports muarc (python-control and scipy: seconds of CPU) and loads the kernel
# once, then forks one child per line read: a whole process that the test signals and that
# exits through the interpreter's shutdown; its parent reports the exit status it waited for
CHILD = textwrap.dedent(
    """
    import os
    import sys
    import time
    from muarc.adaptive import EstimatorSettings
    from muarc.controllers import LoopController, pid_controller
    from muarc.signals import Interrupted, catch_signals
    from muarc.sim import StageModel, SumOfCosines, simulate

    stage = StageModel(A=[[0.0, 1.0], [0.0, -0.5]], b_u=[0.0, 1.0],
                       E=[[0.0, 0.0], [1.0, 0.0]], c_y=[1.0, 0.0], c_v=[0.0, 1.0],
                       c_v2=[0.0, 1.0], rest_state=[1.0, 0.0], mass=1.0, viscous=0.5)
    est = EstimatorSettings(theta_min=(0.5, 0.0, 0.0, -1.0), theta_max=(2.0, 1.0, 1.0, 1.0),
                            alpha=0.0, nu=0.1, rho_M=1e3, gamma0=(1.0, 1.0, 1.0, 1.0),
                            theta0=(1.0, 0.5, 0.0, 0.0), tau_f=0.004)
    loop = LoopController(pid_controller(2e3, 1e4, 60.0, 1e-3), est, adaptive=True, beta=50.0)
    tr = SumOfCosines((0.01,), (1.0,), duration=2.0)
    simulate(loop, tr, twin=stage, duration=0.01, n_sub=1000)  # the kernel loaded or compiled
    for line in sys.stdin:  # the file the next child's stderr goes to
        pid = os.fork()
        if pid == 0:
            fd = os.open(line.strip(), os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
            os.dup2(fd, 2)
            os.close(fd)
            break
        print(f"exit {os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])}", flush=True)
    else:
        sys.exit(0)
    t = time.perf_counter()
    simulate(loop, tr, twin=stage, duration=0.5, n_sub=1000)
    # the pid, and the 200 s run's time at this pace
    print(f"running {os.getpid()} {400 * (time.perf_counter() - t)!r}", flush=True)
    try:
        with catch_signals():
            simulate(loop, tr, twin=stage, duration=200.0, n_sub=1000)
    except Interrupted as exc:
        print(f"interrupted ({exc.args[0]}) at {time.monotonic()!r}", file=sys.stderr)
        sys.exit(exc.exit_code)
    print("finished", flush=True)
    """
)


@pytest.fixture(scope="module")
def forking_child():
    """The parent process of ``CHILD`` and a queue of its output lines (children's included)."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    lines = queue.Queue()

    def read():
        for line in proc.stdout:
            lines.put(line)
        lines.put("")  # the parent is gone

    threading.Thread(target=read, daemon=True).start()
    yield proc, lines
    proc.kill()  # its children have exited; its own shutdown is not under test
    proc.wait()
    proc.stdin.close()


def _next_line(proc, lines, timeout=120):
    line = lines.get(timeout=timeout)
    if not line:
        pytest.fail(f"the parent of the children exited: {proc.communicate()[1]}")
    return line


# slow: a real process (forked with the kernel loaded) gets the signal and exits with its code
@POSIX
@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_signal_stops_a_long_simulation_within_a_second(forking_child, tmp_path, sig, code):
    proc, lines = forking_child
    errfile = tmp_path / "stderr"
    proc.stdin.write(f"{errfile}\n")
    proc.stdin.flush()
    line = _next_line(proc, lines)
    assert line.startswith("running "), (line, errfile.read_text())
    _, pid, full = line.split()
    out, status = [], None
    try:
        # well inside the 200 s run: its set-up (the trajectory sampled) takes about 0.2 %
        # of the run's time, a fifth of this wait or less, at any pace
        time.sleep(max(0.2, 0.01 * float(full)))
        t0 = time.monotonic()
        os.kill(int(pid), sig)
        while status is None:
            line = _next_line(proc, lines, timeout=60)
            if line.startswith("exit "):
                status = int(line.split()[1])
            else:
                out.append(line)
        waited = time.monotonic() - t0
    finally:
        if status is None:  # the child's exit line read, so that the next test reads its own
            os.kill(int(pid), signal.SIGKILL)
            while not _next_line(proc, lines, timeout=60).startswith("exit "):
                pass
    err = errfile.read_text()
    assert status == code, err
    assert "finished" not in "".join(out)
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"interrupted ({signal.Signals(sig).name}) at ")
    # the clean-up path started within a chunk (~0.2 s on a quiet machine, about 1 % of the
    # whole run); the exit, with the interpreter's own shutdown, within a few seconds.  Both
    # limits grow with the child's own pace (the run's time it measured), so that a loaded
    # machine does not fail them; a signal honoured only when the kernel ends would take
    # the whole run (>= 10 s on a quiet machine)
    full = float(full)
    reacted = float(last.rsplit(" ", 1)[1]) - t0  # CLOCK_MONOTONIC is system-wide
    assert reacted < max(1.0, 0.05 * full), f"{reacted:.2f} s to see the signal ({full:.1f} s run)"
    assert waited < max(5.0, 0.25 * full), f"{waited:.2f} s to exit ({full:.1f} s run)"


@POSIX
def test_sighup_is_handled_and_blocked_like_sigterm():
    assert set(HANDLED_SIGNALS) == {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
    with pytest.raises(Interrupted) as info, catch_signals():
        os.kill(os.getpid(), signal.SIGHUP)
        time.sleep(1.0)  # the handler raises at the next bytecode; the sleep is not reached
    assert (info.value.signum, info.value.exit_code, info.value.args[0]) == (1, 129, "SIGHUP")
    seen = []
    with pytest.raises(Interrupted), catch_signals():
        with signals_blocked():
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(0.2)
            seen.append("inside")  # deferred: the block finishes first
        time.sleep(1.0)  # delivered when the block ends: the sleep is cut short
        seen.append("after")
    assert seen == ["inside"]


@POSIX
def test_blocked_signals_wait_even_when_another_thread_receives_them():
    """The OS mask covers the main thread only: the handler itself defers inside the block."""
    go, done = threading.Event(), threading.Event()

    def idle():
        go.wait(5)
        done.wait(5)

    t = threading.Thread(target=idle)
    t.start()
    seen = []
    try:
        with pytest.raises(Interrupted) as info, catch_signals():
            with signals_blocked():
                signal.pthread_kill(t.ident, signal.SIGTERM)  # delivered to the idle thread
                go.set()
                for _ in range(50):  # 0.5 s of bytecodes: the Python handler runs meanwhile
                    time.sleep(0.01)
                seen.append("inside")
            seen.append("after")
    finally:
        done.set()
        t.join(5)
    assert seen == ["inside"] and info.value.signum == signal.SIGTERM


@POSIX
def test_pending_flag_stops_a_worker_thread_and_clears_after_the_block():
    """A worker thread does not receive the signal; it sees the flag at its next check."""
    stopped = []
    ready = threading.Event()

    def work():
        ready.set()
        try:
            for _ in range(1000):  # up to 10 s of "chunks" of 10 ms
                raise_if_interrupted()
                time.sleep(0.01)
        except Interrupted as exc:
            stopped.append(exc.signum)

    with pytest.raises(Interrupted), catch_signals():
        worker = threading.Thread(target=work)
        worker.start()
        try:
            ready.wait(5)
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5.0)  # interrupted at once
        finally:
            worker.join(5)
    assert stopped == [signal.SIGTERM]
    assert interrupt_pending() == 0
    raise_if_interrupted()  # outside the block: nothing pending, returns


def test_outside_the_main_thread_catch_signals_changes_nothing():
    box = []

    def run():
        before = signal.getsignal(signal.SIGTERM)
        with catch_signals():
            box.append(signal.getsignal(signal.SIGTERM) is before)

    t = threading.Thread(target=run)
    t.start()
    t.join()
    assert box == [True]


def _sleep_until_interrupted(seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        time.sleep(0.001)


def test_signal_swallowed_by_a_weakref_callback_is_delivered_again(capsys):
    """Python cannot raise out of a weakref callback (the import system runs them on every
    import): the handler's Interrupted is printed as "Exception ignored" and lost unless the
    hook sends it again."""
    import weakref

    class Thing:
        pass

    thing = Thing()
    seen = []
    hook_before = sys.unraisablehook
    ref = weakref.ref(thing, lambda _r: (seen.append("cb"), signal.raise_signal(signal.SIGINT)))
    with pytest.raises(Interrupted) as caught:
        with catch_signals():
            del thing
            assert seen == ["cb"]  # the callback ran and its exception was swallowed
            _sleep_until_interrupted(5.0)
    assert caught.value.signum == signal.SIGINT
    assert ref() is None
    assert "Exception ignored" not in capsys.readouterr().err
    assert sys.unraisablehook is hook_before  # restored when the block ends


def test_a_swallowed_signal_raised_meanwhile_is_not_delivered_again():
    """The main thread's next check raises the swallowed signal: its clean-up must not be
    cut short by the delivery the hook had asked for."""
    import weakref

    class Thing:
        pass

    thing = Thing()
    ref = weakref.ref(thing, lambda _r: signal.raise_signal(signal.SIGINT))
    cleaned = []
    with catch_signals():
        try:
            del thing  # the callback's Interrupted is swallowed
            raise_if_interrupted()  # what the next check between pieces of work does
        except Interrupted:
            _sleep_until_interrupted(0.3)  # a clean-up longer than the delivery delay
            cleaned.append("done")
    assert cleaned == ["done"]
    assert ref() is None
