"""Reproduce configuration: TOML loading and one error listing every problem."""

import pytest

from muarc.studies.chen2013.config import ConfigError, ReproduceConfig, load_config


def test_defaults_reproduce_the_paper():
    cfg = load_config()
    assert cfg == ReproduceConfig()
    assert cfg.design.rs_target == 1.13  # paper §4.2: robust-stability margin 1.13
    assert cfg.design.max_order == 9  # eq. (20) is 9th order
    assert cfg.experiments.final_window_s == 10.0  # paper §5: eF over the last 10 s
    assert cfg.experiments.speeds == ("low", "high")


def test_toml_overrides(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[design]\nrs_target = 1.2\nn_omega = 50\n[experiments]\nspeeds = ["low"]\n')
    cfg = load_config(f)
    assert cfg.design.rs_target == 1.2
    assert cfg.design.n_omega == 50
    assert cfg.experiments.speeds == ("low",)
    assert cfg.ident == ReproduceConfig().ident


def test_int_accepted_for_float():
    cfg = load_config(overrides={"design": {"rs_target": 2}})
    assert cfg.design.rs_target == 2.0
    assert isinstance(cfg.design.rs_target, float)


def test_quick_reduces_but_keeps_steps():
    cfg = load_config(quick=True)
    assert cfg.quick
    assert cfg.design.n_omega < ReproduceConfig().design.n_omega
    assert cfg.experiments.duration_s < ReproduceConfig().experiments.duration_s
    assert cfg.experiments.speeds == ("low", "high")


def test_all_problems_in_one_error(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(
        "colour = 3\n"
        "[design]\nrs_target = 'big'\nn_omega = 1.5\nbogus = 1\n"
        "[ident]\nperiods = true\n"
    )
    with pytest.raises(ConfigError) as exc:
        load_config(f)
    msg = str(exc.value)
    assert len(exc.value.problems) == 5
    for part in (
        "unknown key 'colour'",
        "'design.rs_target' must be float",
        "'design.n_omega' must be int",
        "unknown key 'design.bogus'",
        "'ident.periods' must be int",
    ):
        assert part in msg


@pytest.mark.parametrize(
    ("over", "msg"),
    [
        ({"ident": {"periods": 1}}, "ident.periods must be >= 2"),
        ({"design": {"rs_target": -1.0}}, "design.rs_target must be > 0"),
        ({"design": {"omega_min": 10.0, "omega_max": 1.0}}, "omega_min < design.omega_max"),
        ({"experiments": {"duration_s": 5.0}}, "duration_s must exceed final_window_s"),
        ({"experiments": {"speeds": ["fast"]}}, "speeds must be a non-empty subset"),
        ({"design": 3}, "'design' must be a table"),
        ({"design": {"rs_target": float("nan")}}, "must be finite"),
    ],
)
def test_impossible_values(over, msg):
    with pytest.raises(ConfigError, match=msg):
        load_config(overrides=over)


@pytest.mark.parametrize(
    ("over", "msg"),
    [
        # issue 11: settings that passed validation and then crashed with a traceback
        ({"ident": {"seed": -1}}, "ident.seed must be >= 0 (an integer; a numpy seed), got -1"),
        ({"design": {"rs_target": 1e9}}, "design.rs_target must be > 0 and <= 10"),
        ({"design": {"omega_min": 1e-300}}, "design.omega_min must be >= 0.0001 (rad/s)"),
        ({"design": {"omega_max": 1e300}}, "design.omega_max must be > 0 and <= 1e+07"),
        (
            {"ident": {"periods": 100000}},
            "ident.periods = 100000 needs about 232.8 GiB (limit 4 GiB: at most 1716 periods",
        ),
        (
            {"experiments": {"duration_s": 1e9}},
            "experiments.duration_s = 1e+09 s needs about 1.86e+06 GiB at 5 kHz "
            "(limit 4 GiB: at most 2147 s)",
        ),
        ({"ident": {"velocity_target": 0.0}}, "ident.velocity_target must be > 0 and <= 10"),
        ({"design": {"max_order": 0}}, "design.max_order must be >= 1 and <= 200"),
        ({"design": {"d_order": 9}}, "design.d_order must be >= 0 and <= 8"),
        ({"design": {"n_omega": 10**6}}, "design.n_omega must be >= 20 and <= 5000"),
        ({"design": {"dk_iterations": 100}}, "design.dk_iterations must be >= 1 and <= 20"),
    ],
)
def test_values_that_cannot_work_are_refused(over, msg):
    with pytest.raises(ConfigError) as exc:
        load_config(overrides=over)
    assert len(exc.value.problems) == 1
    assert msg in exc.value.problems[0]


def test_largest_admissible_values_pass():
    from muarc.studies.chen2013.config import LIMITS

    load_config(overrides={"ident": {"periods": 1716}, "experiments": {"duration_s": 2147.0}})
    for key in ("rs_target", "n_omega", "dk_iterations", "d_order", "max_order"):
        load_config(overrides={"design": {key: LIMITS[key][1]}})


def test_quick_keeps_smaller_durations():
    cfg = load_config(quick=True, overrides={"experiments": {"duration_s": 8.0,
                                                             "final_window_s": 0.5}})  # fmt: skip
    assert (cfg.experiments.duration_s, cfg.experiments.final_window_s) == (8.0, 0.5)


def test_folder_and_binary_config_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="is a folder, expected a TOML file"):
        load_config(tmp_path)
    b = tmp_path / "x.bin"
    b.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(ConfigError, match=r"is not a text file \(not UTF-8 at byte 0\)"):
        load_config(b)


def test_invalid_toml(tmp_path):
    f = tmp_path / "x.toml"
    f.write_text("[design\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(f)


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_config(tmp_path / "nope.toml")


def test_shipped_defaults_file_matches_the_dataclasses():
    from importlib import resources

    path = resources.files("muarc.studies.chen2013") / "defaults.toml"
    assert load_config(path) == ReproduceConfig()
