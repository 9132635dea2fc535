"""Configuration: YAML loading, schema validation (defaults filled) and typed parameter sets.

The schema (``hoplib/schemas/config.schema.yaml``, package data read with :mod:`importlib.resources`; the
workflow's ``workflow/schemas/config.schema.yaml`` links to it) documents every key with its unit and is the
only home of the defaults: the settings dataclasses here (and ``studies.montecarlo.TrackerSettings``) carry
none of their own and are built from a validated config with ``from_config``.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import importlib.resources
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "ConfigError",
    "REPO_ROOT",
    "SCHEMA_PATH",
    "load_schema",
    "schema_defaults",
    "load_config",
    "validate_config",
    "config_hash",
    "Spacecraft",
    "BodyParams",
    "MeshSettings",
    "SCPSettings",
    "WarmStartSettings",
]

REPO_ROOT = Path(__file__).resolve().parents[2]
#: the packaged schema (a file inside the installed library, not a path into the repository tree)
SCHEMA_PATH = Path(str(importlib.resources.files("hoplib") / "schemas" / "config.schema.yaml"))
#: the paper campaign's config of a source checkout (the CLI's default ``--config``)
DEFAULT_CONFIG = REPO_ROOT / "config" / "config.yaml"
#: the paper's published numbers (reference data for the side-by-side tables, not settings)
PAPER_REFERENCE = REPO_ROOT / "config" / "paper.yaml"


class ConfigError(ValueError):
    """The configuration has an unknown key, a wrong type, or a value out of range."""


def _fill_defaults(schema: Mapping[str, Any], inst: Any) -> None:
    if not isinstance(inst, dict):
        return
    for key, sub in schema.get("properties", {}).items():
        if key not in inst and "default" in sub:
            inst[key] = json.loads(json.dumps(sub["default"]))
        if key in inst and isinstance(sub, Mapping):
            _fill_defaults(sub, inst[key])


@functools.cache
def _packaged_schema_text() -> str:
    return importlib.resources.files("hoplib").joinpath("schemas", "config.schema.yaml").read_text()


_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _safe_load(text: str) -> Any:
    """``yaml.safe_load`` through libyaml's parser when present (the same safe constructor)."""
    return yaml.load(text, Loader=_SAFE_LOADER)  # noqa: S506 - a safe loader


@functools.cache
def _packaged_schema() -> dict:
    """The packaged schema parsed once per process (callers get a deep copy)."""
    return _safe_load(_packaged_schema_text())


def load_schema(schema_path: str | Path | None = None) -> dict:
    """The config schema as a dict: the packaged one (parsed once per process, a fresh copy each call), or
    the YAML file ``schema_path``."""
    if schema_path is None:
        return copy.deepcopy(_packaged_schema())
    return yaml.safe_load(Path(schema_path).read_text())


def schema_defaults(section: str) -> dict:
    """Defaults of every key of config section ``section`` (e.g. ``"montecarlo"``), from the schema.

    Keys without a default (required ones) are absent.  Useful to build a complete section in code:
    ``TrackerSettings.from_config({**schema_defaults("montecarlo"), "runs": 4})``.
    """
    props = load_schema().get("properties", {})
    if section not in props:
        raise ConfigError(f"the config schema has no section {section!r}")
    return {
        k: json.loads(json.dumps(v["default"]))
        for k, v in props[section].get("properties", {}).items()
        if "default" in v
    }


def validate_config(cfg: dict, schema_path: str | Path | None = None) -> dict:
    """Validate ``cfg`` in place against the schema (the packaged one unless ``schema_path`` is given);
    defaults filled; raise ConfigError naming the key."""
    import jsonschema

    schema = load_schema(schema_path)
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(cfg), key=lambda e: list(e.absolute_path))
    if errors:
        msgs = []
        for e in errors[:10]:
            where = "/".join(str(p) for p in e.absolute_path) or "<top level>"
            msgs.append(f"{where}: {e.message}")
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(msgs))
    _fill_defaults(schema, cfg)
    sc = cfg.get("spacecraft", {})
    if sc and sc["m_dry_kg"] >= sc["m_wet_kg"]:
        raise ConfigError("spacecraft: m_dry_kg must be smaller than m_wet_kg")
    for mid, (a, b) in cfg["missions"].items():
        for s in (a, b):
            if s not in cfg["sites_km"]:
                raise ConfigError(f"missions/{mid}: unknown site {s!r} (not in sites_km)")
        if a == b:
            raise ConfigError(f"missions/{mid}: origin and target are the same site")
    if list(cfg["tf_grid_h"]) != sorted(cfg["tf_grid_h"]):
        raise ConfigError("tf_grid_h: flight times must be ascending")
    return cfg


def load_config(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> dict:
    """Read a YAML config (default: the repository's config/config.yaml), merge ``overrides`` and validate."""
    path = Path(path) if path is not None else DEFAULT_CONFIG
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}")
    cfg = _safe_load(path.read_text()) or {}
    if overrides:
        _deep_update(cfg, overrides)
    return validate_config(cfg)


def _deep_update(base: dict, upd: Mapping[str, Any]) -> None:
    for k, v in upd.items():
        if isinstance(v, Mapping) and isinstance(base.get(k), dict):
            _deep_update(base[k], v)
        else:
            base[k] = v


def config_hash(section: Any) -> str:
    """Short stable hash of a config slice (for run metadata)."""
    return hashlib.sha256(json.dumps(section, sort_keys=True, default=str).encode()).hexdigest()[:16]


def settings_from_config(cls: type, section: Mapping[str, Any], name: str) -> Any:
    """Instance of the settings dataclass ``cls`` from config section ``name`` (a validated config's
    slice: every field present, no unknown key; the schema fills the defaults).  ConfigError otherwise."""
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(section) - set(names))
    if unknown:
        raise ConfigError(f"{name}: unknown key(s) {unknown}")
    missing = [k for k in names if k not in section]
    if missing:
        raise ConfigError(
            f"{name}: missing key(s) {missing} (validate the config first: the schema holds the defaults)"
        )
    return cls(**{k: section[k] for k in names})


class _FromConfig:
    #: the config section the class is built from
    SECTION: str = ""

    @classmethod
    def from_config(cls, section: Mapping[str, Any]):
        """Build from the validated config section (every key present; see :func:`settings_from_config`)."""
        return settings_from_config(cls, section, cls.SECTION or cls.__name__)


@dataclasses.dataclass(frozen=True)
class Spacecraft(_FromConfig):
    """Spacecraft (config ``spacecraft``): masses kg, thrust kN (= kg km/s^2), Isp s, g0 m/s^2."""

    SECTION = "spacecraft"

    m_wet_kg: float
    m_dry_kg: float
    thrust_max_kN: float
    isp_s: float
    g0_m_s2: float

    @property
    def v_ex_kms(self) -> float:
        """Exhaust velocity Isp g0, km/s."""
        return self.isp_s * self.g0_m_s2 / 1000.0

    @property
    def u_max_kms2(self) -> float:
        """Maximum thrust acceleration at wet mass, km/s^2."""
        return self.thrust_max_kN / self.m_wet_kg


@dataclasses.dataclass(frozen=True)
class BodyParams(_FromConfig):
    """Eros: rotation rate rad/s (about +z), density kg/m^3; mu km^3/s^2 and mean radius km
    (ballistic baseline only).  Config ``body``."""

    SECTION = "body"

    omega_rad_s: float
    density_kg_m3: float
    mu_km3_s2: float
    mean_radius_km: float


@dataclasses.dataclass(frozen=True)
class MeshSettings(_FromConfig):
    """Checks of a body read from a mesh file and of the sites asked for on it (config ``mesh``): the mean
    radius (km) above which a mesh read without ``scale`` is taken as metres, how far off the surface a
    requested site may lie, in mean edge lengths of the mesh (dimensionless), the command line's default
    ``--surface-tol`` on the config's body (km), and by what fraction the volume of a body's clearance or
    audit mesh may differ from its gravity mesh's (dimensionless)."""

    SECTION = "mesh"

    metre_radius_km: float
    site_tolerance_edges: float
    cli_surface_tol_km: float
    volume_rel_tol: float


@dataclasses.dataclass(frozen=True)
class SCPSettings(_FromConfig):
    """SCP settings (config ``scp``, paper Sec. III-B); lengths km."""

    SECTION = "scp"

    n_intervals: int
    gravity_source: str
    d_safe_km: float
    glide_slope_deg: float
    glide_radius_km: float
    pointing_cos: float
    trust_init_km: float
    trust_min_km: float
    trust_max_km: float
    trust_shrink: float
    trust_grow: float
    w_virtual: float
    w_slack: float
    tol_position_km: float
    tol_virtual: float
    tol_slack_km: float
    max_iterations: int
    formulation: str
    interior_points: int
    adaptive_point: bool
    gravity_points: int
    contraction_start: int
    contraction_ratio: float
    contraction_factor: float
    contraction_release: str
    contraction_progress_kg: float | None
    polish_passes: int
    audit_margin_km: float
    replay_tol_km: float
    replay_vtol_kms: float
    audit_samples: int
    replay_substeps: int
    site_normal_radius_km: float
    conic_solver: str
    trust_rule: str
    scvx_rho: tuple
    scvx_shrink: float
    scvx_grow: float
    scvx_trust_min_km: float
    scvx_merit_weights: tuple
    keep_active_points: bool
    scvx_stop_rel: float
    tol_fuel_kg: float | None
    tol_fuel_move_km: float
    glide_membership: str
    audit_glide_tol_km: float
    glide_reach_km: float
    glide_band_km: float
    glide_band_start: int


@dataclasses.dataclass(frozen=True)
class WarmStartSettings(_FromConfig):
    """Physics-informed BO warm start (config ``warmstart``, paper Sec. III-A); lengths km."""

    SECTION = "warmstart"

    control_box_km: float
    n_nodes: int
    effort_stride: int
    weights: tuple
    phi_buf_km: float
    n_trials: int
    n_startup_trials: int
    accel_unit: str
    objective_transform: str
    clear_tol_km: float


@dataclasses.dataclass(frozen=True)
class DataSettings(_FromConfig):
    """Input data files (config ``data``): the environment variable naming the search path, the shape,
    clearance and audit plate models (file names) and every file's URL and sha256 (``files``)."""

    SECTION = "data"

    search_path_env: str
    shape: str
    clearance_shape: str
    audit_shape: str
    files: Mapping[str, Any]


@dataclasses.dataclass(frozen=True)
class GravityGridSettings(_FromConfig):
    """Gravity grid (config ``gravity_grid``): fine spacing km, box half extents km, outer level factor and
    half extents km (None: no outer level)."""

    SECTION = "gravity_grid"

    spacing_km: float
    half_extent_km: Any
    outer_factor: int
    outer_half_extent_km: Any


@dataclasses.dataclass(frozen=True)
class SelectionSettings(_FromConfig):
    """Flight-time selection of a sweep (config ``selection``): the method (paper eq. utopia)."""

    SECTION = "selection"

    method: str


@dataclasses.dataclass(frozen=True)
class AblationSettings(_FromConfig):
    """Warm-start ablation (config ``ablation``): the seed it runs."""

    SECTION = "ablation"

    seed: int


@dataclasses.dataclass(frozen=True)
class PerturbationSettings(_FromConfig):
    """Target perturbation study (config ``perturbation``): targets per trajectory, offset km, trust radius
    km, and the first reference of every re-solve ("nominal": the nominal hop, the paper's protocol;
    "shifted": the nominal hop moved toward the displaced target,
    :func:`hoplib.studies.perturbation.shifted_reference`)."""

    SECTION = "perturbation"

    n_targets: int
    offset_km: float
    trust_km: float
    first_reference: str

    def __post_init__(self) -> None:
        if self.first_reference not in ("nominal", "shifted"):
            raise ConfigError("perturbation.first_reference must be nominal or shifted, "
                              f"got {self.first_reference!r}")


#: the top-level keys of the campaign itself (sites, missions, seeds, the t_f grid, partial reruns)
CAMPAIGN_KEYS = ("sites_km", "missions", "seeds", "tf_grid_h", "missions_only", "seeds_only")


@dataclasses.dataclass(frozen=True)
class CampaignSettings:
    """The campaign's top-level keys: sites_km (name -> [x, y, z] km), missions (id -> [origin, target]),
    seeds, tf_grid_h (h, ascending), missions_only / seeds_only (partial reruns; None: all)."""

    sites_km: Mapping[str, Any]
    missions: Mapping[str, Any]
    seeds: tuple[int, ...]
    tf_grid_h: tuple[float, ...]
    missions_only: tuple[str, ...] | None
    seeds_only: tuple[Any, ...] | None

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> CampaignSettings:
        """From a validated config (its top-level keys :data:`CAMPAIGN_KEYS`)."""
        sub = {k: cfg[k] for k in CAMPAIGN_KEYS}
        st = settings_from_config(cls, sub, "campaign")
        for name, conv in (("seeds", int), ("tf_grid_h", float)):
            object.__setattr__(st, name, tuple(conv(v) for v in getattr(st, name)))
        for name in ("missions_only", "seeds_only"):
            v = getattr(st, name)
            object.__setattr__(st, name, None if v is None else tuple(v))
        return st


def load_paper_reference(path: str | Path | None = None) -> dict:
    """The paper's published numbers (``config/paper.yaml`` unless ``path`` is given), validated against
    the packaged ``schemas/paper.schema.yaml``: section (table3, catalog, warmstart, ablation, seeds,
    reprojection, montecarlo, perturbation) -> its numbers.  ConfigError naming the key."""
    import jsonschema

    p = PAPER_REFERENCE if path is None else Path(path)
    ref = yaml.safe_load(p.read_text()) or {}
    text = importlib.resources.files("hoplib").joinpath("schemas/paper.schema.yaml").read_text()
    validator = jsonschema.Draft202012Validator(yaml.safe_load(text))
    errors = sorted(validator.iter_errors(ref), key=lambda e: list(e.absolute_path))
    if errors:
        where = "/".join(str(x) for x in errors[0].absolute_path) or "<top level>"
        raise ConfigError(f"{p}: {where}: {errors[0].message}")
    return ref
