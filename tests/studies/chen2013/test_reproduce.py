"""`muarc reproduce --quick` end to end: files, keys, figures, acceptance, bad config,
the output-folder contract and signals (issue 11)."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace

import pytest

from muarc.cli import main
from muarc.outputs import MANIFEST, read_manifest
from muarc.studies.chen2013 import reproduce as reproduce_module
from muarc.studies.chen2013.config import load_config
from muarc.studies.chen2013.reproduce import ReproduceResult, _write_results, reproduce
from muarc.studies.chen2013.steps import CaseMetrics, StudyResults
from tests.studies.chen2013.conftest import QUICK_REPRODUCE

SRC = str(Path(__file__).resolve().parents[3] / "src")


def strict_loads(text):
    """json.loads that refuses NaN / Infinity (the tokens Python's json writes by default)."""

    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=refuse)


PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
METRICS = {"eM_um", "eF_um", "eS_um", "L2e_um", "L2u"}


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.open_tags = [], []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs)["src"])
        if tag not in ("img", "meta", "br"):
            self.open_tags.append(tag)

    def handle_endtag(self, tag):
        assert self.open_tags and self.open_tags[-1] == tag, f"unbalanced </{tag}>"
        self.open_tags.pop()


@pytest.mark.slow
@QUICK_REPRODUCE
def test_three_files_and_contract_keys(quick_reproduce):
    out, res = quick_reproduce
    for name in ("report.html", "report.md", "results.json"):
        assert (out / name).is_file()
    r = strict_loads((out / "results.json").read_text())
    assert r["design"] == res.results["design"]
    assert r == res.results
    for k in ("mu_rs", "mu_np", "mu_rp", "rs_margin", "perf_scale"):
        assert isinstance(r["design"][k], float)
    assert isinstance(r["design"]["order"], int)
    assert isinstance(r["paper_controller"]["rs_margin"], float)
    for k in ("M", "B", "Af", "fit_max_error_db"):
        assert isinstance(r["identification"][k], float)
    for speed in ("low", "high"):
        for case in ("C1", "C2", "C1_paperK"):
            assert METRICS <= set(r["experiments"][speed][case])
    assert r["timing_s"]["total"] > 0
    # the report points to the campaign answering the trajectory question (issue 15)
    assert "muarc campaign trajectory-sensitivity --out DIR" in (out / "report.md").read_text()
    # the comparison designs: the paper's printed G1 G2 and the data-driven weight
    assert set(r["design_variants"]) == {"paper_model", "data_weight"}
    assert r["design_variants"]["paper_model"]["rs_margin"] >= 1.13
    # the compared designs: direct order 9 (no reduction) meets the RS target; D-G-K on the
    # real-parameter model has the larger robstab margin there than the study's controller
    comp = r["design_comparison"]["designs"]
    assert list(comp) == ["reduced_dk", "fixed_order_9", "dgk_real"]
    assert comp["reduced_dk"]["rs_margin"] == r["design"]["rs_margin"]
    assert comp["fixed_order_9"]["order"] == 9 and comp["fixed_order_9"]["rs_margin"] >= 1.13
    assert comp["dgk_real"]["rs_margin_real_model"] > comp["reduced_dk"]["rs_margin_real_model"]
    assert set(comp["fixed_order_9"]["tracking"]) == {"low", "high"}
    assert (out / "fig_mu_designs.png").read_bytes()[:8] == PNG_MAGIC
    # no temporary folder left behind: the report is the only entry of its parent
    assert [p.name for p in out.parent.iterdir()] == ["report"]
    # the folder is marked as a muarc report, every file listed
    man = read_manifest(out)
    assert man["kind"] == "reproduce" and man["complete"] is True
    assert set(man["files"]) == {p.name for p in out.iterdir()} - {MANIFEST}
    # folder mode from the umask, not mkdtemp's 0700
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o777 & ~umask
    assert r["null_values"] == {}
    assert r["design"]["status"] == "ok"
    # the data-driven weight pins rho at its bound: the status says so (issue 11)
    assert r["design_variants"]["data_weight"]["status"] == "rho_at_upper_bound"


@pytest.mark.slow
@QUICK_REPRODUCE
def test_printed_K_margins_labelled_everywhere(quick_reproduce):
    # issue 11: the printed K's RS margin on eq. 7's G1 G2 (0.918) and on the identified
    # model (about 1.02) are shown both, labelled, on the terminal and in the report
    out, res = quick_reproduce
    pc = res.results["paper_controller"]
    assert pc["rs_margin_on_paper_model"] == pytest.approx(0.918, abs=0.002)
    assert 0.99 < pc["rs_margin"] < 1.05
    text = res.summary_text()
    assert (
        f"RS margin {pc['rs_margin_on_paper_model']:.3f} on eq. 7's printed G1*G2, "
        f"{pc['rs_margin']:.3f} on the identified G1*G2" in text
    )
    md = (out / "report.md").read_text()
    assert f"margin {pc['rs_margin_on_paper_model']:.3f} on eq. 7's printed G1·G2" in md
    assert f"{pc['rs_margin']:.3f} on the identified G1·G2" in md
    assert "rho at its search bound 1e3" in md
    assert "SPEC" not in md


@pytest.mark.slow
@QUICK_REPRODUCE
def test_acceptance_on_quick_run(quick_reproduce):
    _, res = quick_reproduce
    r = res.results
    # C1 beats C2 in eM and eF at both speeds (issue: reproduce acceptance)
    for speed in ("low", "high"):
        ex = r["experiments"][speed]
        assert ex["C1"]["eM_um"] < ex["C2"]["eM_um"]
        assert ex["C1"]["eF_um"] < ex["C2"]["eF_um"]
        # theta_1 converges to the twin's M within 2 %
        assert r["theta_hat"][speed]["M_error_percent"] < 2.0
    d = r["design"]
    assert d["rs_margin"] >= 1.13
    assert d["order"] <= 9
    assert d["stable_on_twin"]


@pytest.mark.slow
@QUICK_REPRODUCE
def test_html_references_valid_pngs(quick_reproduce):
    out, _ = quick_reproduce
    page = _Page()
    page.feed((out / "report.html").read_text())
    assert page.open_tags == ["html"] or page.open_tags == []
    assert len(page.images) >= 8
    assert len(page.images) == len(set(page.images))
    for src in page.images:
        data = (out / src).read_bytes()
        assert data[:8] == PNG_MAGIC, src
    md = (out / "report.md").read_text()
    for src in page.images:
        assert f"({src})" in md


_PROBE = """<!DOCTYPE html><html><body><iframe id="r" src="report.html" width="1200"
height="900"></iframe><script>
document.getElementById("r").onload = function () {
  var doc = this.contentDocument, imgs = doc.images, n = 0, bad = [];
  for (var i = 0; i < imgs.length; i++) {
    if (imgs[i].complete && imgs[i].naturalWidth > 0) { n++; } else { bad.push(imgs[i].src); }
  }
  var out = document.createElement("pre");
  out.id = "result";
  out.textContent = "IMAGES_OK=" + n + " BAD=" + bad.join(",") + " TITLE=" + doc.title;
  document.body.appendChild(out);
};
</script></body></html>"""


@pytest.mark.slow
@QUICK_REPRODUCE
@pytest.mark.skipif(shutil.which("chromium") is None, reason="headless Chromium not installed")
def test_report_renders_in_headless_chromium(quick_reproduce, tmp_path):
    # the report opens in a real browser: every image decodes, no console errors
    out, _ = quick_reproduce
    site = tmp_path / "site"
    shutil.copytree(out, site)
    (site / "probe.html").write_text(_PROBE)
    base = [
        "chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
        "--no-first-run", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--allow-file-access-from-files", "--virtual-time-budget=10000",
        f"--user-data-dir={tmp_path / 'profile'}",
    ]  # fmt: skip
    dom = subprocess.run(
        [*base, "--dump-dom", (site / "probe.html").as_uri()],
        check=True, capture_output=True, text=True, timeout=120,
    ).stdout  # fmt: skip
    page = _Page()
    page.feed((out / "report.html").read_text())
    assert f"IMAGES_OK={len(page.images)} BAD= TITLE=muarc" in dom
    shot = tmp_path / "shot.png"
    run = subprocess.run(
        [*base, "--enable-logging=stderr", "--v=0", f"--screenshot={shot}",
         "--window-size=1200,3000", (site / "report.html").as_uri()],
        check=True, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert "CONSOLE" not in run.stderr
    assert shot.read_bytes()[:8] == PNG_MAGIC


def test_bad_config_one_error_nothing_written(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[design]\nrs_target = 'x'\nfoo = 1\n[experiments]\nduration_s = -1.0\n")
    out = tmp_path / "out"
    assert main(["reproduce", "--config", str(cfg), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "3 problem(s)" in err
    assert "design.rs_target" in err and "design.foo" in err and "duration_s" in err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [cfg]


# --- the output folder contract (issue 11) ---------------------------------------------


def _no_work(monkeypatch):
    """Fail if reproduce starts any work."""

    def fail(*args, **kwargs):
        raise AssertionError("work started although the output folder is refused")

    monkeypatch.setattr(reproduce_module, "_step_identification", fail)


def test_user_file_in_out_is_kept_and_nothing_written(tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    out = tmp_path / "out"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    for extra in ([], ["--force"]):
        assert main(["reproduce", "--quick", "--out", str(out), *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("muarc: error: output folder")
        assert "is not empty and not a muarc output (it holds thesis.tex)" in err
        assert [p.name for p in tmp_path.iterdir()] == ["out"]
        assert [p.name for p in out.iterdir()] == ["thesis.tex"]
        assert (out / "thesis.tex").read_text() == "years of work"


@pytest.mark.parametrize(
    ("name", "why"),
    [("", "is an empty name"), (".", "is the current folder"), ("..", "is the current folder")],
)
def test_empty_and_current_folder_refused(tmp_path, monkeypatch, capsys, name, why):
    _no_work(monkeypatch)
    work = tmp_path / "work"
    work.mkdir()
    (work / "mine.txt").write_text("mine")
    monkeypatch.chdir(work)
    assert main(["reproduce", "--quick", "--out", name]) == 2
    assert why in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["mine.txt", "work"]


def test_home_and_file_refused(tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert main(["reproduce", "--out", str(tmp_path)]) == 2
    assert "is the home folder" in capsys.readouterr().err
    f = tmp_path / "f.txt"
    f.write_text("x")
    assert main(["reproduce", "--out", str(f)]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    assert f.read_text() == "x"


def test_previous_report_needs_force(tmp_path, monkeypatch, capsys):
    from muarc.outputs import output_folder

    _no_work(monkeypatch)
    out = tmp_path / "rep"
    with output_folder(out, kind="reproduce") as o:
        o.write_text("report.md", "old")
    assert main(["reproduce", "--out", str(out)]) == 2
    assert "holds a previous muarc output; pass --force to replace it" in capsys.readouterr().err
    assert (out / "report.md").read_text() == "old"


def test_read_only_parent_refused_before_work(tmp_path, monkeypatch, capsys):
    _no_work(monkeypatch)
    monkeypatch.setattr(os, "access", lambda *a, **k: False)
    assert main(["reproduce", "--quick", "--out", str(tmp_path / "rep")]) == 2
    assert "is read-only" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_staging_created_before_work_and_removed_on_failure(tmp_path, monkeypatch):
    seen = []

    def fail(cfg, twin, prog):
        seen.extend(p.name for p in tmp_path.iterdir())
        raise RuntimeError("identification failed")

    monkeypatch.setattr(reproduce_module, "_step_identification", fail)
    with pytest.raises(RuntimeError, match="identification failed"):
        reproduce(load_config(quick=True), out_dir=tmp_path / "rep", verbose=False)
    # the staging folder and the writer's lock beside the target, both gone after the failure
    assert sorted(n.split("-tmp-")[0] for n in seen) == [".rep.muarc", ".rep.muarc-lock"]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["bin.toml", "folder"])
def test_binary_or_folder_config_one_error(tmp_path, capsys, name):
    cfg = tmp_path / name
    if name == "folder":
        cfg.mkdir()
    else:
        cfg.write_bytes(bytes(range(256)))
    assert main(["reproduce", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "--config" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("toml", "msg"),
    [
        ("[ident]\nseed = -1\n", "ident.seed must be >= 0"),
        ("[design]\nrs_target = 1e9\n", "design.rs_target must be > 0 and <= 10"),
        ("[design]\nomega_min = 1e-300\nomega_max = 1e300\n", "design.omega_max must be"),
        ("[ident]\nperiods = 100000\n", "ident.periods = 100000 needs about 232.8 GiB"),
    ],
)
def test_config_that_cannot_work_refused_before_work(tmp_path, monkeypatch, capsys, toml, msg):
    _no_work(monkeypatch)
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml)
    assert main(["reproduce", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert msg in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["c.toml"]


def test_nan_metric_written_as_null_with_reason():
    # issue 11: a valid config (final window 0.5 s) gives eS = NaN; results.json must be
    # strict JSON with null and the reason, and the terminal summary must say n/a
    nan = float("nan")
    m = CaseMetrics(66.5, 37.1, nan, 6.8, 1.2, 0.02, 8.0, False)
    design = SimpleNamespace(
        design_json=lambda: {"rs_margin": 1.17, "full_rs_margin": nan},
        paper_controller_json=lambda pub: {"rs_margin": 1.02},
        variants=(),
    )
    study = StudyResults(
        version="x",
        quick=True,
        ident=SimpleNamespace(to_json=lambda: {"M": 0.61}),
        design=design,
        experiments=SimpleNamespace(
            metrics={"low": {"C1": m}}, theta={}, final_window_s=0.5, runs={}
        ),
        twin={"M": 0.61},
        published_rs_margin=1.13,
        published_table1_low={},
        timings={"total": 1.0},
    )
    written = {}
    out = SimpleNamespace(write_text=lambda name, text: written.update({name: text}))
    r = _write_results(out, study)
    data = strict_loads(written["results.json"])
    assert data == r
    assert data["experiments"]["low"]["C1"]["eS_um"] is None
    assert data["design"]["full_rs_margin"] is None
    assert set(data["null_values"]) == {"experiments.low.C1.eS_um", "design.full_rs_margin"}
    assert "inside the final 0.5 s" in data["null_values"]["experiments.low.C1.eS_um"]
    r.update(design={**r["design"], "order": 9, "perf_scale": 0.75, "mu_rs": 0.85,
                     "mu_np": 75.0, "mu_rp": 75.0, "rs_target": 1.13,
                     "rs_margin_on_paper_model": 1.06},
             paper_controller={"rs_margin": 1.02, "rs_margin_on_paper_model": 0.918,
                               "published_rs_margin": 1.13},
             identification={"M": 0.61, "B": 0.23, "Af": 0.15, "fit_max_error_db": 0.1},
             design_variants={})  # fmt: skip
    res = ReproduceResult(Path("o"), Path("h"), Path("m"), Path("j"), r)
    text = res.summary_text()
    assert "     n/a" in text and "note: experiments.low.C1.eS_um is null: eS is measured" in text


def _start(out: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": SRC}
    return subprocess.Popen(
        [sys.executable, "-m", "muarc.cli", "reproduce", "--quick", "--out", str(out), *extra],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def _wait_for(p: subprocess.Popen, marker: str, timeout: float = 300.0) -> list[str]:
    lines, t0 = [], time.monotonic()
    while time.monotonic() - t0 < timeout:
        line = p.stderr.readline()
        if not line:
            break
        lines.append(line)
        if marker in line:
            return lines
    raise AssertionError(f"{marker!r} not seen: {lines}")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("sig", "code", "marker"),
    [(signal.SIGTERM, 143, "[1/4]"), (signal.SIGINT, 130, "[2/4]")],
)
def test_signal_during_a_step_cleans_up(tmp_path, sig, code, marker):
    # issue 11: SIGTERM/SIGINT during any step: no .muarc-tmp folder left, exit 143/130,
    # one line on stderr, no traceback (a process of its own: the signal and exit code)
    out = tmp_path / "rep"
    p = _start(out)
    try:
        _wait_for(p, marker)
        assert any(".muarc-tmp-" in q.name for q in tmp_path.iterdir())
        assert (tmp_path / ".rep.muarc-lock").is_file()  # the writer's lock, while it works
        p.send_signal(sig)
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == code
    name = signal.Signals(sig).name
    assert err.strip().splitlines()[-1] == f"muarc: interrupted ({name}); partial outputs removed"
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
