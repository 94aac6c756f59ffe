"""Validated parameter sets, loaded from TOML (``load_params``), changed by ``with_overrides``."""

from maglev.config.errors import ParameterError
from maglev.config.overrides import with_overrides
from maglev.config.parameter_set import (
    FILE_KEYS,
    ParameterSet,
    load_params,
    load_params_with_provenance,
    params_from_dict,
    params_to_toml,
)
from maglev.config.sections import (
    ControllerParams,
    GuidewayParams,
    MagnetParams,
    PreviewParams,
    ScenarioParams,
    SensorsParams,
    VehicleParams,
    WeightSet,
)

__all__ = [
    "FILE_KEYS",
    "ControllerParams",
    "GuidewayParams",
    "MagnetParams",
    "ParameterError",
    "ParameterSet",
    "PreviewParams",
    "ScenarioParams",
    "SensorsParams",
    "VehicleParams",
    "WeightSet",
    "load_params",
    "load_params_with_provenance",
    "params_from_dict",
    "params_to_toml",
    "with_overrides",
]
