"""Config of the model-error study: the truth models (config ``montecarlo.truth_models``), the study's
settings (config ``model_error``) and the data files each truth model needs."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from hoplib.config import settings_from_config

__all__ = ["NOMINAL", "TruthModel", "truth_models_from_config", "ModelErrorSettings", "NOT_FLIGHT_KEYS",
           "NEAR15A_FILES",
           "label_files", "truth_model_files", "check_data_files"]

NOMINAL = "nominal"
#: keys of the ``model_error`` section that configure the gravity comparison, not the flights
NOT_FLIGHT_KEYS = ("gravity_table",)


@dataclass(frozen=True)
class TruthModel:
    """One truth model.  name: job/table key; shape: plate-model file name of another shape, or None;
    density_scale: factor on the design density (-), or "near15a" (GM matched to NEAR15A's);
    com_offset_km: (3,) centre-of-mass offset, km, or "near15a" (to NEAR15A's centre of mass)."""

    name: str
    shape: str | None = None
    density_scale: float | str = 1.0
    com_offset_km: tuple[float, float, float] | str = (0.0, 0.0, 0.0)

    @property
    def needs_near15a(self) -> bool:
        return self.density_scale == "near15a" or self.com_offset_km == "near15a"


_MODEL_KEYS = {"name", "shape", "density_scale", "com_offset_km"}


def _model_from_entry(i: int, e: dict) -> TruthModel:
    if not isinstance(e, dict) or "name" not in e:
        raise ValueError(f"montecarlo.truth_models[{i}]: an entry needs a name, got {e!r}")
    unknown = set(e) - _MODEL_KEYS
    if unknown:
        raise ValueError(f"montecarlo.truth_models[{i}] ({e['name']}): unknown key(s) {sorted(unknown)}")
    name = str(e["name"])
    if not name.replace("_", "").isalnum():
        raise ValueError(f"montecarlo.truth_models[{i}]: name {name!r} must be letters, digits and '_'")
    s = e.get("density_scale", 1.0)
    if s != "near15a" and not (isinstance(s, int | float) and np.isfinite(s) and s > 0):
        raise ValueError(f"truth model {name}: density_scale must be > 0 or 'near15a', got {s!r}")
    d = e.get("com_offset_km", [0.0, 0.0, 0.0])
    if d != "near15a":
        d = np.asarray(d, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)):
            raise ValueError(
                f"truth model {name}: com_offset_km must be [x, y, z] km or 'near15a', "
                f"got {e.get('com_offset_km')!r}"
            )
        d = tuple(float(x) for x in d)
    shape = e.get("shape")
    return TruthModel(name, str(shape) if shape else None, s if s == "near15a" else float(s), d)


def truth_models_from_config(entries) -> list[TruthModel]:
    """The truth models of config ``montecarlo.truth_models`` (a list of {name, shape?, density_scale?,
    com_offset_km?}), validated (unique names; 'nominal', the design model, is reserved and always flown)."""
    models = [_model_from_entry(i, e) for i, e in enumerate(entries or [])]
    names = [m.name for m in models]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"montecarlo.truth_models: duplicate name(s) {dup}")
    if NOMINAL in names:
        raise ValueError(f"montecarlo.truth_models: the name {NOMINAL!r} is reserved for the design model")
    return models


@dataclass(frozen=True)
class ModelErrorSettings:
    """Config ``model_error``: runs per trajectory (the first ``runs`` of the nominal Monte Carlo's draws),
    seeds flown, open_loop_substeps (RK4 steps per node interval of the open-loop replay),
    tube_points_per_interval (reference samples per SCP interval for the closed-loop shape difference),
    exact_check_runs (runs of the first trajectory re-flown on the exact shape difference),
    clearance_shape (plate model of the audited clearance)."""

    runs: int
    seeds: tuple[int, ...]
    open_loop_substeps: int
    tube_points_per_interval: int
    exact_check_runs: int
    clearance_shape: str

    def __post_init__(self) -> None:
        for k in ("runs", "open_loop_substeps", "tube_points_per_interval", "exact_check_runs"):
            object.__setattr__(self, k, int(getattr(self, k)))
        object.__setattr__(self, "seeds", tuple(int(x) for x in self.seeds))
        for k in ("runs", "open_loop_substeps", "tube_points_per_interval"):
            if getattr(self, k) < 1:
                raise ValueError(f"model_error.{k} must be >= 1, got {getattr(self, k)}")
        if self.exact_check_runs < 0:
            raise ValueError(f"model_error.exact_check_runs must be >= 0, got {self.exact_check_runs}")

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> ModelErrorSettings:
        """From the validated ``model_error`` section (every key present); ``gravity_table`` configures the
        gravity comparison (:mod:`hoplib.studies.model_error.near`), not the flights."""
        own = {k: v for k, v in section.items() if k not in NOT_FLIGHT_KEYS}
        return settings_from_config(cls, own, "model_error")


NEAR15A_FILES = ("n15acoeff.tab", "n15acoeff.lbl")


def label_files(datafile: str, data_files) -> list[str]:
    """["resources/<label>"] of a data file whose PDS label (.lbl) is declared in ``data_files``, else []."""
    lbl = datafile.rsplit(".", 1)[0] + ".lbl"
    return [f"resources/{lbl}"] if lbl in data_files else []


def truth_model_files(entry: dict | None, data_files) -> dict:
    """Extra input files of a truth-model job (``entry`` from montecarlo.truth_models, None = design model):
    the truth shape and its label when it names one, NEAR15A and its label for the 'near15a' keywords."""
    entry = entry or {}
    out: dict = {}
    if entry.get("shape"):
        out["truth_shape"] = f"resources/{entry['shape']}"
        out["truth_shape_lbl"] = label_files(entry["shape"], data_files)
    if "near15a" in (entry.get("density_scale"), entry.get("com_offset_km")):
        out["near15a"] = f"resources/{NEAR15A_FILES[0]}"
        out["near15a_lbl"] = f"resources/{NEAR15A_FILES[1]}"
    return out


def check_data_files(config: dict) -> None:
    """Raise ValueError naming the key unless every file the model-error study reads (truth shapes, the
    clearance shape, the gravity-table shapes, NEAR15A and its label) is a ``data.files`` entry."""
    files = config["data"]["files"]
    me_cfg = config["model_error"]
    need = [
        (f"montecarlo.truth_models {m['name']}: shape", m["shape"])
        for m in config["montecarlo"].get("truth_models") or []
        if m.get("shape")
    ]
    need += [("model_error.clearance_shape", me_cfg["clearance_shape"])]
    need += [("model_error.gravity_table.shapes", f) for f in me_cfg["gravity_table"]["shapes"]]
    need += [("NEAR15A", f) for f in NEAR15A_FILES]
    for what, f in need:
        if f not in files:
            raise ValueError(f"{what} {f} is not in data.files (add its url and sha256 there)")
