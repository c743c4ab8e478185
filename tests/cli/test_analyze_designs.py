"""``muarc analyze`` on the designs ``muarc design`` makes: its own weights, its own loop.

A default (derived-weights, w-plane) design of a gallery stage and a paper-weights
design of the paper's plant are analysed from the files alone; the margins must be
the ones the design printed and recorded, and a controller file whose recorded design
does not fit the model is refused with one line.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import shutil

import control as ct
import pytest

from muarc.cli import main
from muarc.design import analyze_controller, load_weights
from muarc.io import ModelFile, load_model, save_model
from muarc.studies.chen2013 import paper
from tests.stage_gallery import designed

# a design and three analyses through the CLI (the gantry's identify and design are the
# session's shared ones, which this unit may build): what the unit tests of analyze cannot
# check, the margins of a CLI design read back from its files alone
pytestmark = pytest.mark.slow

LOOP_KEYS = ("crossover_hz", "gain_margin_lower", "gain_margin_upper", "phase_margin_deg",
             "delay_margin_s", "disk_margin")  # fmt: skip


def _run(argv, capsys) -> tuple[int, str, str]:
    rc = main([*argv, "--quiet"])
    out, err = capsys.readouterr()
    return rc, out, err


def _design(wd, model, *extra) -> str:
    """``muarc design --quick`` into ``wd/K.json``; its stdout (module fixtures: no capsys)."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["design", str(model), "--out", str(wd / "K.json"), "--quick",
                   "--no-feedforward", "--quiet", *extra])  # fmt: skip
    assert rc == 0
    return buf.getvalue()


@pytest.fixture(scope="module")
def gantry(tmp_path_factory):
    """The gantry (non-collocated first mode, 250 us delay): identify, default design.

    The session's shared defaults-only run of the stage gallery (tests/stage_gallery.py),
    copied: analyze writes beside the files, never into the shared folder.
    """
    shared = designed(tmp_path_factory, "gantry")
    wd = tmp_path_factory.mktemp("gantry")
    for f in ("model.json", "K.json"):
        shutil.copy2(shared / f, wd / f)
    return wd, (shared / "design.txt").read_text()


@pytest.fixture(scope="module")
def paper_plant(tmp_path_factory):
    """The paper's plant as a model file (nominal G1 G2, full P, wunc of eq. 19)."""
    wd = tmp_path_factory.mktemp("paper")
    plant = {"nominal": ct.ss(paper.G1() * paper.G2()), "full": ct.ss(paper.P()),
             "wunc": ct.ss(paper.weights()["wunc"])}  # fmt: skip
    save_model(wd / "plant.json", ModelFile(kind="plant", name="paper stage", systems=plant))
    return wd, _design(wd, wd / "plant.json", "--weights", "paper", "--sample-rate", "5000")


def _printed_loop(text: str) -> list[str]:
    return [ln.strip() for ln in text.splitlines() if ln.strip().startswith(("loop (", "disk "))]


def _same_loop(analysed: dict, recorded: dict) -> None:
    for k in LOOP_KEYS:
        a, r = float(analysed[k]), float(recorded[k])
        assert a == r or a == pytest.approx(r, rel=1e-6), k


def test_default_design_is_analysed_on_its_own_sampled_loop(gantry, capsys):
    wd, printed = gantry
    k = json.loads((wd / "K.json").read_text())
    # the design records its weights, its design plant and how it was made from the model
    assert {"W1", "W2", "W3", "G_design"} <= set(k["systems"])
    facts = k["data"]["design"]["design_plant"]
    assert facts["kind"] == "w_plane" and facts["computation_delay_samples"] == 1
    rc, out, err = _run(["analyze", str(wd / "K.json"), str(wd / "model.json"), "--out",
                         str(wd / "rep")], capsys)  # fmt: skip
    assert rc == 0, err
    assert "wunc" not in err
    # the lines the design printed, verbatim: same loop, same formatting
    assert _printed_loop(out) == _printed_loop(printed) and len(_printed_loop(out)) == 2
    assert "loop (sampled at 2000 Hz): crossover " in out
    an = json.loads((wd / "rep" / "analysis.json").read_text())
    des = k["data"]["design"]
    _same_loop(an["loop"], des["loop"])
    # mu on the design's grid, plant and weights.  Both RS margins are certified lower bounds
    # of the exact one, 1/||W3 T||_inf by the Hamiltonian norm of the recorded loop: each
    # within the mu upper bound's tolerance below it (seen: design 6e-5, analyze 1.6e-4), so
    # they agree with each other to that tolerance, not to rounding
    from muarc.design.controller_file import read_design_record
    from muarc.robust.norms import hinfnorm

    kf = load_model(wd / "K.json", kind="controller")
    rec = read_design_record(kf)
    T = ct.feedback(ct.ss(kf.systems["G_design"]) * ct.ss(kf.systems["K"]), 1)
    exact = 1.0 / hinfnorm(ct.ss(rec.weights["W3"]) * T)[0]
    for margin in (an["rs_margin"], des["rs_margin"]):
        assert exact * (1 - 1e-3) <= margin <= exact * (1 + 1e-7)
    assert an["mu_np"] == pytest.approx(des["mu_np"], rel=1e-3)
    assert an["weights_source"].startswith("recorded in") and an["sample_rate_hz"] == 2000.0
    md = (wd / "rep" / "report.md").read_text()
    rows = ("| crossover |", "| lower gain margin |", "| upper gain margin |", "| phase margin |",
            "| delay margin |", "samples) |", "| disk margin alpha |", "| RS margin 1/mu_RS |",
            "| mu_NP (peak) |", "| mu_RP (peak) |", "| controller order | ",
            "| sample rate | 2000 Hz |", "w-plane model")  # fmt: skip
    for row in rows:
        assert row in md, row
    for f in ("mu.png", "loop.png", "sensitivities.png"):
        assert (wd / "rep" / f).stat().st_size > 10_000


def test_recorded_design_that_does_not_fit_the_model_is_refused(gantry, capsys, tmp_path):
    wd, _ = gantry
    model = load_model(wd / "model.json")
    # another stage: twice the compliance (half the mass)
    other = ModelFile(kind="plant", name="other", systems={
        k: (2.0 * v if k.startswith("nominal") else v) for k, v in model.systems.items()},
        data=model.data)  # fmt: skip
    save_model(tmp_path / "other.json", other)
    k = json.loads((wd / "K.json").read_text())
    partial = json.loads(json.dumps(k))
    del partial["systems"]["W2"]
    (tmp_path / "partial.json").write_text(json.dumps(partial))
    alien = json.loads(json.dumps(k))
    alien["data"]["design"]["structure"] = "loopshape"
    (tmp_path / "alien.json").write_text(json.dumps(alien))
    bad_rate = json.loads(json.dumps(k))
    bad_rate["data"]["design"]["design_plant"]["computation_delay_samples"] = -1
    (tmp_path / "bad_rate.json").write_text(json.dumps(bad_rate))
    cases = [
        ("K.json", "other.json",
         "records a design plant G_design that does not fit the model: the responses differ by "
         "up to "),
        ("partial.json", "model.json",
         "structure 'mixsyn' needs weights ['W1', 'W2'] (optional ['W3']), found ['W1', 'W3']"),
        ("alien.json", "model.json",
         "data.design.structure must be one of ['fig3', 'mixsyn'], found 'loopshape'"),
        ("bad_rate.json", "model.json",
         "data.design.design_plant.computation_delay_samples must be an integer in [0, 100], "
         "found -1"),
    ]  # fmt: skip
    for kname, mname, msg in cases:
        kp = wd / kname if kname == "K.json" else tmp_path / kname
        mp = wd / mname if mname == "model.json" else tmp_path / mname
        rep = tmp_path / f"rep_{kname}"
        rc, out, err = _run(["analyze", str(kp), str(mp), "--out", str(rep)], capsys)
        lines = err.strip().splitlines()
        assert rc == 2 and len(lines) == 1 and lines[0].startswith("muarc: error: "), err
        assert msg in lines[0], lines[0]
        assert not rep.exists() and out == ""


def test_paper_design_keeps_its_numbers_and_reports_both_gain_margins(paper_plant, capsys):
    wd, printed = paper_plant
    k = json.loads((wd / "K.json").read_text())
    assert {"wunc", "wd", "wn", "wu", "we", "G_design"} <= set(k["systems"])
    assert k["data"]["design"]["design_plant"] == {"kind": "model", "full": True}
    # the numbers only: the figures of analyze are the gantry test's and the e2e test's
    rc, out, err = _run(["analyze", str(wd / "K.json"), str(wd / "plant.json"), "--out",
                         str(wd / "rep"), "--no-figures"], capsys)  # fmt: skip
    assert rc == 0, err
    assert not list((wd / "rep").glob("*.png"))
    assert "Figures: none (--no-figures)." in (wd / "rep" / "report.md").read_text()
    assert _printed_loop(out) == _printed_loop(printed)
    an = json.loads((wd / "rep" / "analysis.json").read_text())
    des = k["data"]["design"]
    _same_loop(an["loop"], des["loop"])
    assert an["rs_margin"] == pytest.approx(des["rs_margin"], rel=1e-6)
    # a conditionally stable loop: both gain margins
    lo, hi = an["loop"]["gain_margin_lower"], an["loop"]["gain_margin_upper"]
    assert 0 < lo < 1 < hi < math.inf
    md = (wd / "rep" / "report.md").read_text()
    assert f"| lower gain margin | {lo:.4g} ({20 * math.log10(lo):+.1f} dB) |" in md
    assert f"| upper gain margin | {hi:.4g} ({20 * math.log10(hi):+.1f} dB) |" in md


def test_file_without_recorded_weights_falls_back_to_the_paper_weights(paper_plant, capsys):
    wd, _ = paper_plant
    k = json.loads((wd / "K.json").read_text())
    for name in ("wunc", "wd", "wn", "wu", "we", "G_design"):
        del k["systems"][name]
    for key in ("design_plant", "omega_rad_s"):
        del k["data"]["design"][key]
    (wd / "old.json").write_text(json.dumps(k))
    rc, _, err = _run(["analyze", str(wd / "old.json"), str(wd / "plant.json"), "--out",
                       str(wd / "rep_old"), "--no-figures"], capsys)  # fmt: skip
    assert rc == 0, err
    an = json.loads((wd / "rep_old" / "analysis.json").read_text())
    assert an["weights_source"] == "default weights (paper Fig. 3, eq. 19)"
    # as before: the paper weights on the model's nominal system, rho of the design
    m = load_model(wd / "plant.json")
    ref = analyze_controller(load_model(wd / "old.json").systems["K"], m.system("nominal"),
                             load_weights(None, m).weights, structure="fig3",
                             full=m.systems["full"], rho=k["data"]["design"]["rho"])  # fmt: skip
    assert an["mu_rs"] == pytest.approx(ref.mu_rs, rel=1e-9)
    assert an["mu_np"] == pytest.approx(ref.mu_np, rel=1e-9)
    # and the loop margins are still those of the sampled loop the design printed
    _same_loop(an["loop"], k["data"]["design"]["loop"])
