"""Assertions shared by the campaign tests."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from tests.campaign.toy import REF

ROOT = Path(__file__).resolve().parents[2]


def toy_plugin_env(tmp_path: Path) -> dict[str, str]:
    """The environment of a subprocess where the toy case is an installed plug-in.

    A ``*.dist-info`` folder on ``PYTHONPATH`` whose ``entry_points.txt`` lists
    ``tests.campaign.toy`` under ``muarc.campaigns``: the way a package registers
    its cases (a campaign file only names them).
    """
    site = tmp_path / "plugins"
    info = site / "muarc_toy_plugin-0.dist-info"
    info.mkdir(parents=True, exist_ok=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: muarc-toy-plugin\nVersion: 0\n")
    (info / "entry_points.txt").write_text("[muarc.campaigns]\ntoy = tests.campaign.toy\n")
    path = os.pathsep.join([str(site), str(ROOT / "src"), str(ROOT)])
    return {**os.environ, "PYTHONPATH": path}


#: the start of a fresh interpreter where the toy case is registered by import: a campaign
#: naming it then skips the scan of the installed providers, which imports every study
#: (python-control and scipy included: about 2 s of CPU per process)
_TOY_FIRST = "import sys\nimport tests.campaign.toy\n"

#: ``muarc ARGS`` as the console script runs it
CLI = "from muarc.cli import main\nraise SystemExit(main(sys.argv[1:]))\n"


def toy_process(code: str, *args: str) -> subprocess.Popen:
    """``python -c CODE ARGS`` (text pipes) with the toy case registered before ``CODE``.

    For the tests where a separate process is the point (a signal, a kill, a second
    writer) but the discovery of plug-ins is not: that is ``toy_plugin_env``'s.
    """
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), str(ROOT)])}
    return subprocess.Popen(
        [sys.executable, "-c", _TOY_FIRST + code, *args],
        env=env,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def assert_same_results(a, b):
    """Two result tables hold the same runs with bit-identical values (column by column)."""
    a, b = a.sort_by("run"), b.sort_by("run")
    assert a.column_names == b.column_names
    assert a.num_rows == b.num_rows
    for name in a.column_names:
        x = a.column(name).to_numpy(zero_copy_only=False)
        y = b.column(name).to_numpy(zero_copy_only=False)
        if x.dtype.kind == "f":
            # bit for bit: compare the IEEE-754 patterns (NaN and -0.0 included)
            np.testing.assert_array_equal(x.view(np.int64), y.view(np.int64), err_msg=name)
        else:
            np.testing.assert_array_equal(x, y, err_msg=name)
        assert a.column(name).null_count == b.column(name).null_count, name


def assert_every_run_once(table, n_runs):
    runs = np.sort(table.column("run").to_numpy())
    np.testing.assert_array_equal(runs, np.arange(n_runs))


def churn_faults(n_iter: int = 8) -> float:
    """Minor page faults of the calling thread per allocation and release of ~15 MB of
    arrays (the size of a 20 s run's outputs), after two warm-up rounds."""
    import resource

    def once():
        arrs = [np.ones(100_001) for _ in range(18)]
        return sum(float(a[0]) for a in arrs)

    once()
    once()
    f0 = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
    for _ in range(n_iter):
        once()
    return (resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - f0) / n_iter


def toy_toml(
    path: Path,
    runs: int,
    sleep: float = 0.0,
    batch: int | None = None,
    seed: int = 3,
    report: str | None = None,
) -> Path:
    """A campaign file of the toy case: 2 modes x 2 omegas, k and zeta drawn.

    ``report``: the one metric the report shows (2 figures instead of 6), for tests
    where a report is written but its figures are not what is checked.
    """
    lines = [f'case = "{REF}"', f"runs = {runs}", f"seed = {seed}"]
    if batch:
        lines.append(f"batch_size = {batch}")
    if report:
        lines += ["[report]", f'metrics = ["{report}"]']
    lines += [
        "[settings]",
        f"sleep = {sleep}",
        "[grid]",
        'mode = ["a", "b"]',
        "omega = [10.0, 20.0]",
        "[random.k]",
        "uniform = [-0.5, 0.5]",
        "[random.zeta]",
        "normal = [0.1, 0.02]",
    ]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
