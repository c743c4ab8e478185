"""The versioned muarc-model JSON format: exact round trip, clear errors for bad files."""

from __future__ import annotations

import json
import math

import control as ct
import numpy as np
import pytest

from muarc.io import ModelFile, ModelFileError, OutputExistsError, load_model, save_model
from muarc.io.model_files import FORMAT_VERSION


def _model():
    g = ct.ss(ct.tf([2.0, 3.0], [1.0, 0.3, 4.0, 0.0]))
    return ModelFile(
        kind="plant",
        name="x",
        systems={"nominal": g, "static": ct.ss([], [], [], [[2.5]])},
        data={"fit": 97.1, "margin": math.inf, "arr": np.arange(3)},
        descriptions={"nominal": "test"},
    )


def test_round_trip_is_exact(tmp_path):
    m = _model()
    save_model(tmp_path / "m.json", m)
    back = load_model(tmp_path / "m.json", kind="plant")
    for k in ("nominal", "static"):
        a, b = m.system(k), back.system(k)
        for mat in ("A", "B", "C", "D"):
            np.testing.assert_array_equal(np.asarray(getattr(a, mat)), np.asarray(getattr(b, mat)))
    assert back.data == {"fit": 97.1, "margin": "inf", "arr": [0, 1, 2]}
    assert back.descriptions == {"nominal": "test"}
    assert back.format_version == FORMAT_VERSION
    doc = json.loads((tmp_path / "m.json").read_text())
    assert doc["format"] == "muarc-model" and doc["systems"]["nominal"]["dt"] == 0.0


def test_transfer_function_entry_and_discrete(tmp_path):
    doc = {
        "format": "muarc-model",
        "format_version": 1,
        "kind": "controller",
        "systems": {
            "K": {"dt": 0, "num": [10.0, 100.0], "den": [1.0, 1000.0]},
            "K_discrete": {"dt": 0.001, "num": [1.0, -0.5], "den": [1.0, -0.9]},
        },
    }
    (tmp_path / "k.json").write_text(json.dumps(doc))
    m = load_model(tmp_path / "k.json")
    w = np.array([1.0, 100.0, 1e4])
    np.testing.assert_allclose(
        np.asarray(ct.frequency_response(m.system("K"), w).complex).ravel(),
        (10j * w + 100) / (1j * w + 1000),
        rtol=1e-12,
    )
    assert m.system("K_discrete").dt == 0.001


def test_no_overwrite_without_force(tmp_path):
    save_model(tmp_path / "m.json", _model())
    with pytest.raises(OutputExistsError, match="pass --force"):
        save_model(tmp_path / "m.json", _model())
    save_model(tmp_path / "m.json", _model(), force=True)


BASE = {
    "format": "muarc-model",
    "format_version": 1,
    "kind": "plant",
    "systems": {"g": {"dt": 0, "A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]]}},
}


@pytest.mark.parametrize(
    ("change", "msg"),
    [
        ({"format_version": 2}, "format_version 2 is not supported; this muarc reads version 1"),
        ({"format": "other"}, "not a muarc-model file"),
        ({"kind": "weights"}, "kind must be one of"),
        ({"systems": {}}, "'systems' must be a non-empty object"),
        ({"systems": {"g": {"A": [[1.0]], "B": [[1.0]], "C": [[1.0]]}}}, "missing field(s) ['D']"),
        (
            {"systems": {"g": {"A": [[1.0, 2.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]]}}},
            "A must be square",
        ),
        (
            {"systems": {"g": {"A": [[1.0]], "B": [[1.0], [2.0]], "C": [[1.0]], "D": [[0.0]]}}},
            "B has 2 rows, expected 1",
        ),
        (
            {"systems": {"g": {"A": [["x"]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]]}}},
            "A is not a matrix of numbers",
        ),
        ({"systems": {"g": {"dt": -1, "num": [1.0], "den": [1.0, 1.0]}}}, "dt must be 0"),
        ({"systems": {"g": {"num": [1.0, 2.0, 3.0], "den": [1.0, 1.0]}}}, "improper"),
        ({"data": [1, 2]}, "'data' must be an object"),
    ],
)
def test_bad_files(tmp_path, change, msg):
    doc = dict(BASE, **change)
    (tmp_path / "m.json").write_text(json.dumps(doc))
    with pytest.raises(ModelFileError) as exc:
        load_model(tmp_path / "m.json")
    assert msg in str(exc.value)


def test_corrupt_and_wrong_kind(tmp_path):
    (tmp_path / "c.json").write_text('{"format": "muarc-model",\n "format_version": 1,,}')
    with pytest.raises(ModelFileError, match="corrupt JSON at line 2"):
        load_model(tmp_path / "c.json")
    (tmp_path / "p.json").write_text(json.dumps(BASE))
    with pytest.raises(ModelFileError, match="expected a controller file, found a plant file"):
        load_model(tmp_path / "p.json", kind="controller")
    with pytest.raises(ModelFileError, match="has no system 'nominal'; it has \\['g'\\]"):
        load_model(tmp_path / "p.json").system("nominal")
