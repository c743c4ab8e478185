"""Campaign files: parsing, seeds, fingerprints, and every bad input reported at once."""

from __future__ import annotations

import numpy as np
import pytest

from muarc.campaign import CampaignSpecError, load_spec, parse_spec
from muarc.campaign.spec import draw_seed
from tests.campaign.toy import REF, toy_spec


def test_grid_order_runs_and_points():
    spec = toy_spec(runs=3)
    assert (spec.n_points, spec.n_runs) == (4, 12)
    assert spec.varied == ("mode", "omega", "k", "zeta")
    # last grid name varies fastest, as itertools.product
    assert [tuple(p.values()) for p in spec.points()] == [
        ("a", 10.0),
        ("a", 20.0),
        ("b", 10.0),
        ("b", 20.0),
    ]
    assert all(spec.point(g) == p for g, p in enumerate(spec.points()))


def test_seeds_are_spawned_children_of_the_root():
    children = np.random.SeedSequence(2013).spawn(5)
    for d, child in enumerate(children):
        assert draw_seed(2013, d) == int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))
    assert len({draw_seed(2013, d) for d in range(1000)}) == 1000


def test_fingerprint_ignores_run_count_but_not_the_science():
    a = toy_spec(runs=3)
    assert a.with_runs(100).fingerprint() == a.fingerprint()
    assert toy_spec(runs=3, seed=4).fingerprint() != a.fingerprint()
    assert toy_spec(settings={"noise": 0.02}).fingerprint() != a.fingerprint()
    assert toy_spec(random={"k": {"uniform": [-0.5, 0.6]}}).fingerprint() != a.fingerprint()


def test_linspace_geomspace_grids_and_int_to_float():
    spec = toy_spec(
        grid={"omega": {"geomspace": [1, 100, 3]}, "zeta": {"linspace": [0, 1, 2]}},
        random={"zeta": None},
    )
    assert dict(spec.grid)["omega"] == (1.0, 10.0, 100.0)
    assert dict(spec.grid)["zeta"] == (0.0, 1.0)


_BAD = [
    ({"settings": {"omegaa": 1.0}}, "settings: unknown parameter 'omegaa' of case"),
    ({"grid": {"speed": ["low"]}}, "grid: unknown parameter 'speed'"),
    ({"random": {"mass": {"uniform": [0, 1]}}}, "random: unknown parameter 'mass'"),
    ({"random": {"k": {"uniform": [0.2, 0.0]}}}, "random.k: empty range [0.2, 0] (need low"),
    ({"grid": {"omega": []}}, "grid.omega: empty range (no values)"),
    ({"grid": {"omega": {"linspace": [1, 2, 0]}}}, "grid.omega: empty range (linspace with num"),
    ({"runs": -5}, "runs: expected an integer >= 1, got -5"),
    ({"runs": 0}, "runs: expected an integer >= 1, got 0"),
    ({"runs": "10"}, "runs: expected an integer >= 1, got '10'"),
    ({"seed": -1}, "seed: expected an integer >= 0, got -1"),
    ({"batch_size": 0}, "batch_size: expected an integer >= 1, got 0"),
    ({"random": {"k": {"triangular": [0, 1]}}}, "random.k: unknown distribution 'triangular'"),
    ({"random": {"k": {"usample": ["model"]}}}, "usample of an uncertain model is not available"),
    ({"random": {"k": {"normal": [0.0, -1.0]}}}, "normal standard deviation must be >= 0"),
    ({"random": {"mode": {"uniform": [0, 1]}}}, "only real-valued settings can be drawn"),
    ({"settings": {"noise": "high"}}, "settings.noise: expected float, got 'high'"),
    ({"grid": {"mode": ["a", "z"]}}, "grid.mode: expected one of ['a', 'b', 'c'], got 'z'"),
    ({"grid": {"omega": [-1.0, 10.0]}}, "mode=a, omega=-1: omega must be > 0, got -1.0"),
    ({"settings": {"omega": 5.0}}, "grid.omega: also fixed in [settings]"),
    ({"runz": 3}, "unknown key 'runz'"),
    ({"case": "nope"}, "case: unknown case 'nope'"),
    ({"report": {"compare": "k"}}, "report.compare: 'k' is not a grid parameter"),
    ({"report": {"compare": "mode", "values": ["a", "c"]}}, "report.values: expected two of"),
    ({"report": {"compare": "mode", "heatmap": ["omega", "k"]}}, "report.heatmap: expected two"),
    ({"report": {"metrics": ["eS"]}}, "report.metrics: expected a non-empty list"),
]


@pytest.mark.parametrize(("change", "msg"), _BAD)
def test_bad_campaign_one_clear_error(change, msg):
    with pytest.raises(CampaignSpecError) as exc:
        toy_spec(**change)
    assert msg in str(exc.value)
    assert isinstance(exc.value, ValueError)


def test_every_problem_is_listed_in_one_error():
    with pytest.raises(CampaignSpecError) as exc:
        toy_spec(runs=-1, grid={"nope": [1.0], "omega": []}, random={"k": {"uniform": [1.0, 0.0]}})
    assert len(exc.value.problems) == 4
    assert str(exc.value).startswith("invalid campaign <dict> (4 problems): ")


def test_load_spec_from_toml_and_errors(tmp_path):
    f = tmp_path / "sweep.toml"
    f.write_text(f'case = "{REF}"\nruns = 2\n[grid]\nomega = [1.0, 2.0]\n', encoding="utf-8")
    spec = load_spec(f)
    assert (spec.name, spec.n_runs, spec.source) == ("sweep", 4, str(f))
    f.write_text("case = [", encoding="utf-8")
    with pytest.raises(CampaignSpecError, match="not valid TOML"):
        load_spec(f)
    with pytest.raises(CampaignSpecError, match="neither a campaign file nor a shipped"):
        load_spec(tmp_path / "missing.toml")


def test_shipped_campaigns_parse():
    import muarc.studies.chen2013.campaigns  # noqa: F401
    from muarc.campaign import shipped_campaigns

    shipped = shipped_campaigns()
    assert {"paper-montecarlo", "trajectory-sensitivity"} <= set(shipped)
    mc = load_spec("paper-montecarlo")
    assert dict(mc.settings)["K"] == "synthesised" and dict(mc.settings)["controller"] == "C1"
    assert dict(mc.settings)["speed"] == "low" and mc.n_points == 1
    ts = load_spec("trajectory-sensitivity")
    assert {"amax", "jmax", "controller", "speed"} <= set(ts.varied)
    assert ts.report.compare == "controller" and ts.report.heatmap == ("jmax", "amax")


def test_paper_case_rejects_an_impossible_grid_point():
    import muarc.studies.chen2013.campaigns  # noqa: F401

    with pytest.raises(CampaignSpecError) as exc:
        parse_spec({"case": "paper", "grid": {"amax": [10.0, 90.0]}})
    # M amax = 0.61 * 90 > u_max = 50; amax = 10 is fine
    assert "(1 problem): amax=90: the trajectory needs about 55" in str(exc.value)
    with pytest.raises(CampaignSpecError) as exc:
        parse_spec({"case": "paper", "settings": {"duration": 0.5, "final_window": 0.2}})
    assert "duration 0.5 s is shorter than start_dwell + one move (1.56 s)" in str(exc.value)
