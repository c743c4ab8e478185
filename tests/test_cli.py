"""Command line: --help, --version, info, montecarlo, and the one error boundary."""

import subprocess
import sys

import pytest

from muarc import __version__
from muarc.cli import build_parser, main
from muarc.errors import MuarcInputError
from muarc.robust.dk.rs_target import RsTargetError
from muarc.sim import SimulationDivergedError


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"muarc {__version__}"


def test_info_lists_dependency_versions(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    for name in ("muarc", "numpy", "scipy", "control", "slycot"):
        assert name in out
    assert "not installed" not in out.split("matplotlib")[0]


def test_info_compile_leaves_every_kernel_ready(capsys):
    from muarc.sim.loop import _numba_loop
    from muarc.sim.loop_kernel import _substep, row_band
    from muarc.sim.warmup import KERNEL_GROUPS, _compile_group

    assert main(["info", "--compile"]) == 0
    assert "kernels compiled or loaded from the cache in" in capsys.readouterr().out
    # the groups a child process compiled come from the disk cache in this process
    for group in KERNEL_GROUPS:
        _compile_group(group)
    # the batch loop in both forms and the step-by-step runner's kernels hold machine code
    for kernel in (_numba_loop(static_ls=True), _numba_loop(static_ls=False), _substep, row_band):
        assert kernel.signatures
    # the child's kernels came from the disk cache (row_band and _substep may also hold
    # signatures other tests of this process compiled; the loop has its one signature)
    for kernel in (_numba_loop(static_ls=False), _substep, row_band):
        assert kernel.stats.cache_hits
    assert not _numba_loop(static_ls=False).stats.cache_misses


def test_compile_kernels_refuses_a_bad_process_count():
    from muarc.sim.warmup import compile_kernels

    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(MuarcInputError, match=r"processes: expected an integer >= 1, got"):
            compile_kernels(processes=bad)


def test_no_command_prints_help(capsys):
    assert main([]) == 0
    assert "reproduce" in capsys.readouterr().out


def test_reproduce_options():
    args = build_parser().parse_args(["reproduce", "--out", "X", "--quick", "--quiet"])
    assert (args.out, args.quick, args.quiet, args.config) == ("X", True, True, None)
    assert args.force is False
    assert build_parser().parse_args(["reproduce", "--force"]).force is True


def test_console_script_help_runs():
    r = subprocess.run(
        [sys.executable, "-m", "muarc.cli", "--help"], capture_output=True, text=True, check=False
    )
    assert r.returncode == 0
    assert "usage: muarc" in r.stdout


def test_montecarlo_command(capsys):
    assert main(["montecarlo", "--runs", "2", "--duration", "2", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "eM um" in out and "diverged: 0 of 2" in out


def test_montecarlo_bad_runs(capsys):
    assert main(["montecarlo", "--runs", "0", "--quiet"]) == 2
    assert "n_runs must be an integer >= 1" in capsys.readouterr().err


_DUR = "argument --duration: duration must be finite and"


@pytest.mark.parametrize(
    ("argv", "msg"),
    [
        # issue 11: each option is named, and nothing is printed or run before the check
        (["--runs", "-3"], "argument --runs: n_runs must be an integer >= 1, got -3"),
        (["--seed", "-1"], "argument --seed: seed must be an integer >= 0 (a numpy seed), got -1"),
        (
            ["--duration", "1e9"],
            "argument --duration: duration = 1e+09 s needs about 1.86e+06 GiB at 5 kHz "
            "(limit 4 GiB: at most 2147 s)",
        ),
        (
            ["--duration", "nan"],
            "argument --duration: duration must be finite and > 0 (s), got nan",
        ),
        (
            ["--duration", "-2"],
            "argument --duration: duration must be finite and > 0 (s), got -2.0",
        ),
    ],
)
def test_montecarlo_refuses_before_printing(capsys, argv, msg):
    assert main(["montecarlo", *argv]) == 2
    cap = capsys.readouterr()
    assert cap.err == f"muarc: error: {msg}\n"
    assert cap.out == ""


def test_montecarlo_says_what_it_runs(capsys):
    assert main(["montecarlo", "--runs", "1", "--duration", "2"]) == 0
    err = capsys.readouterr().err
    assert "1 runs of C1 = the printed K of eq. 20 + adaptive feedforward" in err
    assert "load_mass in [0, 0.2] kg, Fdis in [-0.2, 0.2] N, Af in [0.1, 0.2] N" in err
    assert "B in [0.15, 0.3] N·s/m" in err


def _fail_with(monkeypatch, exc):
    import muarc.cli.info as info

    def boom(args):
        raise exc

    monkeypatch.setattr(info, "run", boom)


@pytest.mark.parametrize(
    ("exc", "code", "line"),
    [
        (MemoryError(), 1, "muarc: error: out of memory; try smaller settings"),
        (
            ZeroDivisionError("float division by zero"),
            1,
            "muarc: error: ZeroDivisionError: float division by zero (unexpected; run with "
            "--debug for the traceback)",
        ),
        (MuarcInputError("x must be > 0,\n got -1"), 2, "muarc: error: x must be > 0, got -1"),
        (
            RsTargetError("RS target 9 not met even at rho = 0.01"),
            2,
            "muarc: error: RS target 9 not met even at rho = 0.01",
        ),
        (
            SimulationDivergedError("diverged at t = 1.2 s"),
            1,
            "muarc: error: diverged at t = 1.2 s",
        ),
        (
            IsADirectoryError(21, "Is a directory", "cfg"),
            2,
            "muarc: error: [Errno 21] Is a directory: 'cfg'",
        ),
    ],
)
def test_error_boundary_one_line(monkeypatch, capsys, exc, code, line):
    _fail_with(monkeypatch, exc)
    assert main(["info"]) == code
    cap = capsys.readouterr()
    assert cap.err == line + "\n"
    assert "Traceback" not in cap.err


def test_debug_shows_the_traceback(monkeypatch):
    _fail_with(monkeypatch, ZeroDivisionError("x"))
    with pytest.raises(ZeroDivisionError):
        main(["--debug", "info"])


def test_keyboard_interrupt_one_line(monkeypatch, capsys):
    _fail_with(monkeypatch, KeyboardInterrupt())
    assert main(["info"]) == 130
    assert capsys.readouterr().err == "muarc: interrupted (SIGINT); partial outputs removed\n"
