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


# ------------------------------------------------------------------------------ defaults: one home
#: the sections whose schema defaults are the paper's values (the campaign config states them again)
PAPER_SECTIONS = ("spacecraft", "body", "scp", "warmstart", "montecarlo", "selection", "ablation",
                  "perturbation")


def _settings_classes():
    from hoplib.config import (
        AblationSettings,
        BodyParams,
        DataSettings,
        GravityGridSettings,
        MeshSettings,
        PerturbationSettings,
        SCPSettings,
        SelectionSettings,
        WarmStartSettings,
    )
    from hoplib.dynamics.tracker import TrackerSettings
    from hoplib.multistart.settings import CorridorSweepSettings, PortfolioSettings
    from hoplib.studies.model_error.config import ModelErrorSettings
    from hoplib.tour.settings import TourOptions

    return {
        "spacecraft": Spacecraft, "body": BodyParams, "mesh": MeshSettings, "scp": SCPSettings,
        "warmstart": WarmStartSettings,
        "montecarlo": TrackerSettings, "data": DataSettings, "gravity_grid": GravityGridSettings,
        "selection": SelectionSettings, "ablation": AblationSettings, "perturbation": PerturbationSettings,
        "model_error": ModelErrorSettings, "tour": TourOptions, "portfolio": PortfolioSettings,
        "corridor_sweep": CorridorSweepSettings,
    }


def test_every_config_section_but_reference_data_has_one_settings_class():
    """The structured sections of the schema (all but ``paper:``, the published numbers) each have one
    settings class; the top-level keys that are not sections (sites, missions, seeds, the t_f grid, partial
    reruns) are the campaign's (:class:`hoplib.config.CampaignSettings`)."""
    import dataclasses

    from hoplib.config import CAMPAIGN_KEYS, CampaignSettings, load_schema

    props = load_schema()["properties"]
    sections = {k for k, v in props.items() if "properties" in v and k != "paper"}
    assert sections == set(_settings_classes())
    assert set(props) - sections - {"paper"} == set(CAMPAIGN_KEYS)
    camp = CampaignSettings.from_config(load_config())
    assert camp.seeds and camp.tf_grid_h == tuple(sorted(camp.tf_grid_h)) and camp.missions_only is None
    assert [f for f in dataclasses.fields(CampaignSettings) if f.default is not dataclasses.MISSING] == []


def _leaves(node, path=()):
    """(path, leaf schema, required names of its parent) of every property without sub-properties."""
    req = set(node.get("required", []))
    for key, sub in node.get("properties", {}).items():
        if "properties" in sub:
            yield from _leaves(sub, (*path, key))
        else:
            yield (*path, key), sub, req


def test_schema_is_the_only_home_of_defaults():
    """Reference: the packaged schema itself.  No settings dataclass field has a default of its own, each
    dataclass lists exactly its schema section's keys, every settings leaf of the schema has a default or is
    required (``paper:`` holds published numbers, not settings), and the campaign's Monte Carlo choice of
    10 exact-gravity runs is the schema default (it had drifted to 20)."""
    import dataclasses

    from hoplib.config import load_schema, schema_defaults

    schema = load_schema()
    for section, cls in _settings_classes().items():
        fields = dataclasses.fields(cls)
        with_default = [f.name for f in fields if f.default is not dataclasses.MISSING
                        or f.default_factory is not dataclasses.MISSING]
        assert with_default == [], f"{cls.__name__} carries defaults of its own: {with_default}"
        keys = set(schema["properties"][section]["properties"])
        if section == "montecarlo":  # montecarlo.truth_models configures the model-error study
            from hoplib.dynamics.tracker import NOT_TRACKER_KEYS

            keys -= set(NOT_TRACKER_KEYS)
        if section == "model_error":  # model_error.gravity_table configures the gravity comparison
            from hoplib.studies.model_error.config import NOT_FLIGHT_KEYS

            keys -= set(NOT_FLIGHT_KEYS)
        assert {f.name for f in fields} == keys, section
    bare = ["/".join(p) for p, sub, req in _leaves(schema) if p[0] != "paper"
            and "default" not in sub and p[-1] not in req]
    assert bare == [], f"schema leaves with neither a default nor required: {bare}"
    assert schema_defaults("montecarlo")["exact_gravity_runs"] == 10
    assert load_config()["montecarlo"]["exact_gravity_runs"] == 10


def test_settings_are_built_from_the_validated_config_only(tmp_path):
    """Reference: the paper campaign's config, which states every setting explicitly.  A config that omits
    every settings section still yields the same settings objects (the schema fills them with the paper's
    values); a partial section handed to ``from_config`` is refused naming the missing keys."""
    import yaml

    full = load_config()
    minimal = {k: full[k] for k in ("data", "sites_km", "missions")}
    p = tmp_path / "minimal.yaml"
    p.write_text(yaml.safe_dump(minimal))
    cfg = load_config(p)
    for section, cls in _settings_classes().items():
        obj = cls.from_config(cfg[section])
        if section in PAPER_SECTIONS:  # the other sections' campaign values differ from the defaults
            assert dataclasses_asdict(obj) == dataclasses_asdict(cls.from_config(full[section])), section
    with pytest.raises(ConfigError, match="missing key.*m_dry_kg"):
        Spacecraft.from_config({"m_wet_kg": 250.0, "thrust_max_kN": 0.01, "isp_s": 220.0, "g0_m_s2": 9.8})


def dataclasses_asdict(obj) -> dict:
    import dataclasses

    return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(obj).items()}


def test_schema_is_packaged_with_the_library():
    """The library reads its schema from its own package (importlib.resources), not the repository tree;
    the workflow's schema path is the same file."""
    from pathlib import Path

    import hoplib
    from hoplib.config import SCHEMA_PATH

    assert SCHEMA_PATH.is_file()
    assert Path(hoplib.__file__).parent in SCHEMA_PATH.resolve().parents
    wf = Path(__file__).resolve().parents[1] / "workflow" / "schemas" / "config.schema.yaml"
    assert wf.resolve() == SCHEMA_PATH.resolve()


def test_the_papers_numbers_are_reference_data_apart_from_the_config(tmp_path):
    """config/paper.yaml holds the published numbers (validated by its own schema); the config has no
    ``paper:`` section any more, and a bad reference file is refused naming the key."""
    from hoplib.config import PAPER_REFERENCE, load_paper_reference, load_schema

    ref = load_paper_reference()
    assert set(ref["table3"]) == {f"M{i:02d}" for i in range(1, 21)}
    assert ref["table3"]["M01"]["fuel_kg"] == 1.434 and PAPER_REFERENCE.name == "paper.yaml"
    assert "paper" not in load_schema()["properties"] and "paper" not in load_config()
    bad = tmp_path / "paper.yaml"
    bad.write_text("table3: {M01: {pair: P1->P2}}\n")
    with pytest.raises(ConfigError, match="table3/M01"):
        load_paper_reference(bad)
