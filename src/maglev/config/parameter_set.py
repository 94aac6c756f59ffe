"""The complete parameter set and its TOML loader.

``load_params(path)`` is the only way parameter files enter the program. It rejects unknown keys,
wrong types, NaN/inf, out-of-range values and unit tags other than the key's SI unit with a
``ParameterError`` whose message names the file, the dotted key and the allowed range. A relative
``magnet.table_file`` and ``preview.vehicle_map_ride`` are taken relative to the folder of the
parameter file that names them.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, get_args, get_origin

import tomli_w
from pydantic import BaseModel, Field, ValidationError, model_validator
from pydantic.fields import FieldInfo

from maglev.config.errors import ParameterError
from maglev.config.quantity import check_unit, split_tagged
from maglev.config.sections import (
    ControllerParams,
    EstimationParams,
    GuidewayParams,
    MagnetParams,
    MultibodyParams,
    PreviewParams,
    ScenarioParams,
    Section,
    SensorsParams,
    VehicleParams,
)

DEFAULT_FILE = "transrapid_like.toml"
SECTION_NAMES = ("vehicle", "magnet", "guideway", "controller", "scenario", "multibody", "preview",
                 "sensors", "estimation")
"""The sections of a parameter file, in the order the template writes them."""


class ParameterSet(Section):
    """Everything that defines a study: vehicle, magnet, guideway, controller, scenario."""

    name: str = Field("unnamed", min_length=1, max_length=200)
    vehicle: VehicleParams = VehicleParams()
    magnet: MagnetParams = MagnetParams()
    guideway: GuidewayParams = GuidewayParams()
    controller: ControllerParams = ControllerParams()
    scenario: ScenarioParams = ScenarioParams()
    multibody: MultibodyParams = MultibodyParams()
    preview: PreviewParams = PreviewParams()
    sensors: SensorsParams = SensorsParams()
    estimation: EstimationParams = EstimationParams()

    @model_validator(mode="after")
    def _sensor_bandwidths_below_nyquist(self) -> ParameterSet:
        nyquist = 0.5 / self.controller.delta
        for name, sensor in zip(SensorsParams.NAMES, self.sensors.by_signal(), strict=True):
            if sensor.bandwidth >= nyquist:
                raise ValueError(
                    f"sensors.{name}.bandwidth = {sensor.bandwidth} Hz is not below the Nyquist "
                    f"frequency {nyquist:g} Hz of controller.delta = {self.controller.delta} s: the "
                    "low-pass runs at the sampling rate; use 0 for a sensor without one")
        return self

    @model_validator(mode="after")
    def _circuit_eval_needs_a_circuit(self) -> ParameterSet:
        if self.controller.magnet_eval == "circuit" and self.magnet.kind == "table":
            raise ValueError("controller.magnet_eval = 'circuit' evaluates the equivalent circuit, "
                             "but magnet.kind = 'table' has none behind its tables; set "
                             "controller.magnet_eval to 'bspline' (or 'linear')")
        if self.controller.electrical == "eddy-reduced" and (
                self.controller.magnet_eval != "circuit" or self.magnet.kind != "circuit"):
            raise ValueError("controller.electrical = 'eddy-reduced' integrates the equivalent circuit "
                             "in flux coordinates and needs magnet.kind = 'circuit' with "
                             "controller.magnet_eval = 'circuit'; use 'eddy' (any magnet) or 'paper'")
        return self


def _strip_tags(raw: Any, key: str, tags: dict[str, dict[str, str]]) -> Any:
    """Recursively replace tagged values by their value, collecting tags by dotted key."""
    value, tag = split_tagged(raw, key)
    if tag is not None:
        tags[key] = tag
        return value
    if isinstance(value, dict):
        return {k: _strip_tags(v, f"{key}.{k}" if key else k, tags) for k, v in value.items()}
    return value


def _field_at(key: str) -> FieldInfo | None:
    """The schema field a dotted key names (``controller.weights.<preset>.Q`` too), or None."""
    model: type[BaseModel] = ParameterSet
    parts = key.split(".")
    i = 0
    while i < len(parts):
        info = model.model_fields.get(parts[i])
        if info is None:
            return None
        i += 1
        ann = info.annotation
        if get_origin(ann) is dict:  # dict[str, Model]: the next part is the entry's name
            ann = get_args(ann)[1]
            i += 1
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            if i >= len(parts):
                return None
            model = ann
            continue
        return info if i == len(parts) else None
    return None


def _unit_errors(tags: dict[str, dict[str, str]], plain: dict[str, Any]) -> list[str]:
    """Message lines for unit tags that are not the SI unit of their key."""
    lines = []
    for key, tag in tags.items():
        if "unit" not in tag:
            continue
        info = _field_at(key)
        if info is None:  # an unknown key: validation names it
            continue
        value: Any = plain
        for part in key.split("."):
            value = value.get(part) if isinstance(value, dict) else None
        why = check_unit(tag["unit"], info.description, value)
        if why is not None:
            lines.append(f"  key {key}: {why}")
    return lines


def allowed_range(section: str | None, field: str | None) -> str:
    """The bounds of a field as text (``> 0.0 and <= 100000.0``), read from the schema; ``""``
    for an unknown field or one without bounds. ``section`` may be dotted for a sub-table
    (``"sensors.gap"``)."""
    info = _field_at(f"{section}.{field}") if section and field else None
    if info is None:
        return ""
    bounds = []
    for meta in info.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            if getattr(meta, attr, None) is not None:
                bounds.append(f"{sym} {getattr(meta, attr)}")
    return " and ".join(bounds)


def _describe_range(section: str | None, field: str | None) -> str:
    """Meaning and allowed range of a field as text, read from the pydantic schema (``section``
    dotted for a sub-table, e.g. ``"sensors.gap"``)."""
    model = ParameterSet.model_fields.get((section or "").split(".")[0])
    sub = getattr(model, "annotation", None)
    info = getattr(sub, "model_fields", {}).get(field) if field else None
    if section and "." in section:
        info = _field_at(f"{section}.{field}")
    if info is None:
        return ""
    text = allowed_range(section, field)
    if info.description:
        text = f"{info.description}; allowed: {text}" if text else info.description
    return f" ({text})" if text else ""


def _format_validation(err: ValidationError, source: str) -> str:
    lines = [f"{source}: invalid parameters"]
    for e in err.errors():
        loc = [str(p) for p in e["loc"]]
        key = ".".join(loc) if loc else "(top level)"
        section = loc[0] if loc else None
        field = loc[1] if len(loc) > 1 else None
        if section == "sensors" and len(loc) > 2:  # a sensor's sub-table
            section, field = f"{loc[0]}.{loc[1]}", loc[2]
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        got = e.get("input")
        got_txt = "" if e["type"] in ("extra_forbidden", "missing") or isinstance(got, dict) \
            else f", got {got!r}"
        lines.append(f"  key {key}: {msg}{got_txt}{_describe_range(section, field)}")
    return "\n".join(lines)


def params_from_dict(raw: dict[str, Any], source: str = "<dict>") -> tuple[ParameterSet, dict]:
    """Validate a raw (parsed TOML) mapping.

    Parameters
    ----------
    raw : dict
        Parsed TOML, values plain or tagged.
    source : str
        Name of the origin (file path) for error messages.

    Returns
    -------
    params : ParameterSet
    provenance : dict
        Dotted key -> ``{"unit", "provenance", "note"}`` for every tagged value.
    """
    tags: dict[str, dict[str, str]] = {}
    try:
        plain = _strip_tags(raw, "", tags)
    except KeyError as exc:
        raise ParameterError(f"{source}: invalid parameters\n  key {exc.args[0]}") from None
    unit_lines = _unit_errors(tags, plain)
    try:
        params = ParameterSet.model_validate(plain)
    except ValidationError as exc:
        raise ParameterError("\n".join([_format_validation(exc, source), *unit_lines])) from None
    if unit_lines:
        raise ParameterError("\n".join([f"{source}: invalid parameters", *unit_lines]))
    return params, tags


def load_params_with_provenance(path: str | Path | None = None) -> tuple[ParameterSet, dict]:
    """Load a parameter file (default: the shipped transrapid-like set) with its provenance tags.

    Raises
    ------
    ParameterError
        File missing or unreadable, not TOML, or any invalid value.
    """
    if path is None:
        text = resources.files("maglev.data").joinpath(DEFAULT_FILE).read_text(encoding="utf-8")
        source = f"<default {DEFAULT_FILE}>"
    else:
        source = str(path)
        try:
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError(f"{source}: cannot read parameter file ({exc})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{source}: not valid TOML ({exc})") from None
    if path is not None:
        _resolve_file_keys(raw, Path(path).absolute().parent)
    return params_from_dict(raw, source)


FILE_KEYS = (("magnet", "table_file"), ("preview", "vehicle_map_ride"))
"""The (section, key) pairs that name a file: a relative path in a parameter file is taken from
that file's folder."""


def _resolve_file_keys(raw: dict[str, Any], base: Path) -> None:
    """Make every relative path of ``FILE_KEYS`` relative to the folder of the file naming it."""
    for section, name in FILE_KEYS:
        table = raw.get(section)
        if not isinstance(table, dict) or name not in table:
            continue
        entry = table[name]
        holder, key = (entry, "value") if isinstance(entry, dict) and "value" in entry \
            else (table, name)
        value = holder[key]
        if isinstance(value, str) and value and not Path(value).expanduser().is_absolute():
            holder[key] = str(base / value)
        elif isinstance(value, str) and value:
            holder[key] = str(Path(value).expanduser())


def load_params(path: str | Path | None = None) -> ParameterSet:
    """Load and validate a parameter file; ``None`` gives the shipped default set."""
    return load_params_with_provenance(path)[0]


def params_to_toml(params: ParameterSet) -> str:
    """Serialise a parameter set as plain TOML (no tags) that ``load_params`` reads back."""
    data = params.model_dump(mode="json", exclude_none=True)
    return tomli_w.dumps(data)
