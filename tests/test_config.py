"""Configuration: the schema catches bad keys, wrong types and out-of-range values by name."""

from __future__ import annotations

import pytest

from hoplib.config import ConfigError, Spacecraft, load_config


def test_paper_config_loads_with_paper_values():
    cfg = load_config()
    sc = Spacecraft.from_config(cfg["spacecraft"])
    # Table I: v_ex = Isp g0 = 2.157 km/s; u_max = T_max / m_wet = 10 N / 250 kg = 0.04 m/s^2
    assert round(sc.v_ex_kms, 3) == 2.157
    assert sc.u_max_kms2 == pytest.approx(4e-5)
    assert len(cfg["missions"]) == 20 and len(cfg["seeds"]) == 10 and len(cfg["tf_grid_h"]) == 9


@pytest.mark.parametrize(
    "override, needle",
    [
        ({"spacecraft": {"thrust_max_N": 10}}, "thrust_max_N"),  # unknown key (N instead of kN)
        ({"spacecraft": {"thrust_max_kN": 10.0}}, "thrust_max_kN"),  # 10 kN: surely N given as kN
        ({"spacecraft": {"m_dry_kg": 300.0}}, "m_dry_kg"),
        ({"missions": {"M01": ["P1", "P9"]}}, "P9"),
        ({"tf_grid_h": [2.0, 1.5]}, "ascending"),
        ({"body": {"omega_rad_s": "fast"}}, "omega_rad_s"),
        ({"bogus_section": 1}, "bogus_section"),
    ],
)
def test_bad_config_is_refused_naming_the_key(override, needle):
    with pytest.raises(ConfigError, match=needle):
        load_config(overrides=override)


def test_missing_config_file(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "none.yaml")
