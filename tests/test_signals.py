"""Signals: SIGHUP like SIGINT/SIGTERM, the pending flag, and a kernel stopped within ~1 s."""

from __future__ import annotations

import os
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
# would keep the child alive for >= 10 s; chunked, it stops at the next chunk (~0.2 s)
CHILD = textwrap.dedent(
    """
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
    t = time.perf_counter()
    simulate(loop, tr, twin=stage, duration=0.5, n_sub=1000)
    print(f"running {400 * (time.perf_counter() - t)!r}", flush=True)  # the 200 s run's time
    try:
        with catch_signals():
            simulate(loop, tr, twin=stage, duration=200.0, n_sub=1000)
    except Interrupted as exc:
        print(f"interrupted ({exc.args[0]}) at {time.monotonic()!r}", file=sys.stderr)
        sys.exit(exc.exit_code)
    print("finished", flush=True)
    """
)


# slow: a fresh process (imports, kernel loaded) receives the signal and exits with its code
@POSIX
@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_signal_stops_a_long_simulation_within_a_second(sig, code):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, env=env,
    )  # fmt: skip
    try:
        word, full = proc.stdout.readline().split()
        assert word == "running"
        time.sleep(0.5)  # well inside the 200 s run
        t0 = time.monotonic()
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
        waited = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == code, err
    assert "finished" not in out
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
