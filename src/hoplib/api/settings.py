"""The settings of the front door: the config sections a hop uses, the packaged schema's defaults with
overrides, validated section by section (``hoplib/schemas/config.schema.yaml``; units as the schema states:
km, s, kg, h for flight times)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from hoplib.config import ConfigError, Spacecraft, load_schema, schema_defaults


def settings_section(name: str, overrides: Mapping[str, Any] | None) -> dict:
    """Config section ``name``: the schema's defaults with ``overrides``, validated against the schema
    (ConfigError naming the key otherwise; units as the schema states)."""
    import jsonschema

    sec = {**schema_defaults(name), **dict(overrides or {})}
    schema = load_schema()
    sub = {**schema["properties"][name], "definitions": schema.get("definitions", {})}
    err = next(iter(jsonschema.Draft202012Validator(sub).iter_errors(sec)), None)
    if err is not None:
        where = "/".join(str(p) for p in err.absolute_path)
        raise ConfigError(f"settings {name}{'/' + where if where else ''}: {err.message}")
    return sec


def resolve_settings(spacecraft: Spacecraft | Mapping[str, Any] | None,
             settings: Mapping[str, Mapping[str, Any]] | None) -> dict:
    """The config sections a hop uses (``spacecraft``, ``scp``, ``warmstart``, ``selection``): the packaged
    schema's defaults with the overrides, validated (ConfigError naming the key otherwise)."""
    settings = dict(settings or {})
    unknown = sorted(set(settings) - {"scp", "warmstart", "selection", "spacecraft"})
    if unknown:
        raise ConfigError(f"settings: unknown section(s) {unknown}; use scp, warmstart, selection")
    if isinstance(spacecraft, Spacecraft):
        spacecraft = dataclasses.asdict(spacecraft)
    sc = settings_section("spacecraft", {**dict(settings.get("spacecraft", {})), **dict(spacecraft or {})})
    if sc["m_dry_kg"] >= sc["m_wet_kg"]:
        raise ConfigError("spacecraft: m_dry_kg must be smaller than m_wet_kg")
    out = {"spacecraft": sc}
    for name in ("scp", "warmstart", "selection"):
        out[name] = settings_section(name, settings.get(name))
    return out


def schema_defaults_top(key: str) -> Any:
    """The packaged schema's default of top-level key ``key`` (e.g. ``tf_grid_h``, hours)."""
    prop = load_schema()["properties"].get(key)
    if prop is None or "default" not in prop:
        raise ConfigError(f"the config schema has no default for {key!r}")
    return prop["default"]
