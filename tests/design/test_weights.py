"""Weight files: the shipped default is the paper's eq. 19; specs and errors."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.design import WeightSpecError, default_weights_path, load_weights, weight_system
from muarc.io import ModelFile
from muarc.studies.chen2013 import paper

W = np.geomspace(0.1, 1e5, 50)


def _resp(sys):
    return np.asarray(ct.frequency_response(sys, W).complex).ravel()


def test_default_file_is_eq_19():
    # a model holding the paper's G3 as its high-frequency factor: wunc = 2 (G3 - 1)
    mf = ModelFile(
        kind="plant",
        name="p",
        systems={"nominal": ct.ss(paper.G1() * paper.G2()), "high": ct.ss(paper.G3())},
    )
    ws = load_weights(None, mf)
    assert ws.structure == "fig3"
    ref = paper.weights()
    for k in ("wunc", "wd", "wn", "wu", "we"):
        np.testing.assert_allclose(_resp(ws.weights[k]), _resp(ref[k]), rtol=1e-9, err_msg=k)
    assert ws.design["rs_target"] == paper.RS_MARGIN_PUBLISHED
    assert ws.feedforward["theta_min"] == list(paper.C1_SETTINGS.theta_min)
    assert "eq. (19)" in default_weights_path().read_text()


def test_model_weight_fallback_and_missing():
    wunc = ct.ss(ct.tf([2.0, 1.0], [1.0, 10.0]))
    mf = ModelFile(kind="plant", name="p", systems={"nominal": wunc, "wunc": wunc})
    ws = load_weights(None, mf)  # no 'high': falls back to model:wunc
    np.testing.assert_allclose(_resp(ws.weights["wunc"]), _resp(wunc))
    bare = ModelFile(kind="plant", name="p", systems={"nominal": wunc})
    with pytest.raises(WeightSpecError, match="the model file has no system 'wunc'"):
        load_weights(None, bare)


@pytest.mark.parametrize(
    ("spec", "msg"),
    [
        (True, "expected a number"),
        ("wunc", "a string must be 'model:NAME'"),
        ({"num": [1.0, 2.0, 3.0], "den": [1.0, 1.0]}, "improper"),
        ({"num": [1.0], "den": [0.0]}, "den is all zeros"),
        ({"num": ["a"], "den": [1.0]}, "num must be a list of numbers"),
        ({"zeros": [-1.0, -2.0], "poles": [-3.0]}, "improper (2 zeros > 1 poles)"),
        ({"gain": 2.0}, "table keys ['gain'] not understood"),
        ({"relative_error": -1}, "relative_error must be a number > 0"),
        (float("inf"), "must be finite"),
    ],
)
def test_bad_weight_specs(spec, msg):
    with pytest.raises(WeightSpecError) as exc:
        weight_system(spec, "W", None, "w.toml")
    assert msg in str(exc.value) and "w.toml: weight 'W'" in str(exc.value)


def test_zpk_spec():
    w = weight_system({"zeros": [-10.0], "poles": [-1000.0], "gain": 100.0}, "W")
    assert float(w.dcgain()) == pytest.approx(1.0)


def test_mixsyn_file_and_errors(tmp_path):
    p = tmp_path / "w.toml"
    p.write_text(
        'structure = "mixsyn"\n[weights]\nW1 = { num = [0.5, 50.0], den = [1.0, 0.05] }\n'
        "W2 = 0.01\n[design]\nrs_target = 1.5\n"
    )
    ws = load_weights(p)
    assert ws.structure == "mixsyn" and sorted(ws.weights) == ["W1", "W2"]
    for text, msg in [
        ('structure = "x"\n[weights]\n', "structure must be one of"),
        ("[weights]\nwd = 1.0\n", "weight(s) ['wunc', 'wn', 'wu', 'we'] missing"),
        ('structure = "mixsyn"\n[weights]\nW1 = 1.0\nW2 = 1.0\nW9 = 1.0\n', "unknown weight(s)"),
        ("format_version = 3\n[weights]\n", "format_version 3 is not supported"),
        ("[weights\n", "invalid TOML"),
        ("colour = 1\n[weights]\n", "unknown key(s) ['colour']"),
    ]:
        p.write_text(text)
        with pytest.raises(WeightSpecError) as exc:
            load_weights(p)
        assert msg in str(exc.value)
