"""A sweep specification (TOML), validated like a parameter file, and its expansion into points.

The smallest spec::

    scenario = "two-mass"
    controllers = ["C1M", "C2M"]
    duration = 5.0
    [grid]                      # full factorial over dotted parameter keys
    "scenario.seed" = [1, 2, 3, 4]
    "scenario.speed" = [111.1, 166.7]

Every key of the spec:

``scenario``
    A study of ``maglev.studies.STUDIES`` (``two-mass``, ``multibody``, ...).
``controllers``
    Controller presets (case-insensitive); each point runs each of them.
``duration``
    Simulated time of every run [s] (default: the parameter set's ``scenario.duration``).
``params``
    Base parameter file, relative to the spec's folder (default: the shipped set).
``save_runs``
    Keep each run's results file under ``DIR/runs/<point>/`` (default false: the table only).
``[set]``
    Dotted keys fixed for every point (``"magnet.kind" = "ideal"``).
``[grid]``
    Full factorial: every combination of the listed values.
``[list]``
    Points side by side: every key lists as many values, the i-th point takes the i-th of each.
``[sample]``
    ``method = "lhs"`` (Latin hypercube) or ``"random"``, ``n`` points, ``seed``, and
    ``[sample.ranges]``: dotted key to ``[low, high]`` (uniform; integer bounds give integers) or to
    ``{ low, high, log = true }`` (log-uniform).

The designs given are combined as a Cartesian product (grid x list x sample). A dotted key may
end in ``[i]`` to set one entry of a tuple, e.g. ``"controller.weights.two-mass-study.Q[0]"``.
Each controller uses its weight preset in the study (``Study.weights_for``: in ``two-mass`` the
C1M forms use ``two-mass-study-C1M``, the others ``two-mass-study``), so a weight sweep names the
preset of the controllers it means.

Every point is validated when the spec is loaded (an unknown key, a value out of range, or a
combination the parameter schema rejects is a ``ParameterError`` naming the spec file, the design
table and the key), so a sweep never starts with a point that cannot be described.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from maglev.config import FILE_KEYS, ParameterError, ParameterSet, load_params, params_to_toml, with_overrides
from maglev.studies.study import STUDIES, Study, get_study

Value = bool | int | float | str | list[int | float]
_INDEXED = re.compile(r"^(?P<key>[^\[\]]+)\[(?P<index>\d+)\]$")
_SPEC = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


class Range(BaseModel):
    """One sampled key: ``low`` to ``high``, uniform or log-uniform; integers if both bounds are."""

    model_config = _SPEC
    low: int | float
    high: int | float
    log: bool = False

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if not self.low < self.high:
            raise ValueError(f"low must be < high (got {self.low}, {self.high})")
        if self.log and self.low <= 0:
            raise ValueError("log = true needs low > 0")
        return self

    @property
    def integer(self) -> bool:
        """True when both bounds are integers (the samples are then integers too)."""
        return isinstance(self.low, int) and isinstance(self.high, int) and not self.log


class Sample(BaseModel):
    """A random design: ``n`` points, Latin hypercube (``lhs``) or independent (``random``)."""

    model_config = _SPEC
    method: Literal["lhs", "random"] = "lhs"
    n: int = Field(gt=0, le=100000)
    seed: int = Field(0, ge=0)
    ranges: dict[str, Range] = Field(min_length=1)

    @field_validator("ranges", mode="before")
    @classmethod
    def _pairs(cls, value: object) -> object:
        if isinstance(value, dict):
            return {k: ({"low": v[0], "high": v[1]} if isinstance(v, list) and len(v) == 2 else v)
                    for k, v in value.items()}
        return value


class SpecModel(BaseModel):
    """The schema of a sweep file (the module docstring describes every key)."""

    model_config = _SPEC
    scenario: str
    controllers: list[str] = Field(min_length=1)
    duration: float | None = Field(None, gt=0.0)
    params: str | None = None
    save_runs: bool = False
    set: dict[str, Value] = Field(default_factory=dict)
    grid: dict[str, list[Value]] = Field(default_factory=dict)
    list_: dict[str, list[Value]] = Field(default_factory=dict, alias="list")
    sample: Sample | None = None

    @field_validator("duration", mode="before")
    @classmethod
    def _int_duration(cls, value: object) -> object:
        return float(value) if isinstance(value, int) and not isinstance(value, bool) else value

    @field_validator("scenario")
    @classmethod
    def _known_scenario(cls, value: str) -> str:
        if value not in STUDIES:
            raise ValueError(f"unknown scenario {value!r}; choose one of {', '.join(STUDIES)}")
        return value

    @field_validator("grid", "list_")
    @classmethod
    def _non_empty_values(cls, value: dict[str, list]) -> dict[str, list]:
        empty = [k for k, v in value.items() if not v]
        if empty:
            raise ValueError(f"no values for {', '.join(map(repr, empty))}")
        return value

    @field_validator("list_")
    @classmethod
    def _list_lengths_agree(cls, value: dict[str, list]) -> dict[str, list]:
        lengths = {k: len(v) for k, v in value.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"every key needs as many values; got {lengths}")
        return value


@dataclass(frozen=True)
class Point:
    """One point of a sweep: the parameter set of one closed-loop run (per controller).

    Attributes
    ----------
    point_id : str
        Stable name (16 hex digits): a hash of the scenario, the base parameter set and the
        overrides, so a rerun of the same point has the same id (resumption).
    values : dict
        The swept keys (as written in the spec) and their values at this point.
    overrides : dict
        Everything applied to the base set: ``[set]``, ``duration`` and ``values`` (tuple entries
        resolved), as ``with_overrides`` takes them.
    params : ParameterSet
        The validated parameter set of the point.
    """

    point_id: str
    values: dict[str, Any]
    overrides: dict[str, Any]
    params: ParameterSet


@dataclass(frozen=True)
class SweepSpec:
    """A loaded, validated sweep.

    Attributes
    ----------
    source : str
        Where it came from (the file, for messages).
    study : Study
    controllers : tuple of str
        Canonical preset names.
    base : ParameterSet
        The base parameter set (before ``[set]``).
    swept_keys : tuple of str
        The keys of the designs, in spec order (the table's columns).
    points : tuple of Point
    save_runs : bool
        Keep each run's results file.
    """

    source: str
    study: Study
    controllers: tuple[str, ...]
    base: ParameterSet
    swept_keys: tuple[str, ...]
    points: tuple[Point, ...]
    save_runs: bool = False


def _format(exc: ValidationError, source: str) -> str:
    lines = [f"{source}: invalid sweep spec"]
    for e in exc.errors():
        loc = ".".join("list" if p == "list_" else str(p) for p in e["loc"])
        msg = "unknown key" if e["type"] == "extra_forbidden" else e["msg"].removeprefix("Value error, ")
        lines.append(f"  key {loc}: {msg}")
    return "\n".join(lines)


def _get(data: dict, dotted: str) -> Any:
    node: Any = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def resolve(params: ParameterSet, values: dict[str, Any]) -> dict[str, Any]:
    """``values`` as ``with_overrides`` takes them: each ``key[i]`` folded into its tuple.

    Parameters
    ----------
    params : ParameterSet
        The set the entries are taken from (for the entries not set).
    values : dict
        Dotted key (optionally ending in ``[i]``) to value.

    Returns
    -------
    dict
        Dotted key to value; a tuple key holds the whole tuple.

    Raises
    ------
    ParameterError
        ``key[i]`` on a key that is not a tuple, or ``i`` out of its range.
    """
    data = params.model_dump()
    out: dict[str, Any] = {}
    for key, value in values.items():
        m = _INDEXED.match(key)
        if m is None:
            out[key] = value
            continue
        base = m["key"]
        current = out.get(base, _get(data, base))
        if not isinstance(current, tuple | list):
            raise ParameterError(f"key {key}: {base} is not a tuple of values")
        i = int(m["index"])
        if i >= len(current):
            raise ParameterError(f"key {key}: index {i} out of range (the tuple has {len(current)})")
        entries = list(current)
        entries[i] = value
        out[base] = tuple(entries)
    return out


def sample_design(sample: Sample) -> list[dict[str, Any]]:
    """The points of a ``[sample]`` design (seeded: the same spec gives the same points).

    Parameters
    ----------
    sample : Sample
        Method, size, seed and ranges.

    Returns
    -------
    list of dict
        ``sample.n`` mappings of key to value. ``lhs``: each key's range cut into ``n`` equal
        strata (in log space for ``log = true``), each stratum hit exactly once, strata paired at
        random across keys; ``random``: independent uniform draws.
    """
    rng = np.random.default_rng(sample.seed)
    keys = list(sample.ranges)
    n = sample.n
    if sample.method == "lhs":
        u = (np.stack([rng.permutation(n) for _ in keys], axis=1) + rng.random((n, len(keys)))) / n
    else:
        u = rng.random((n, len(keys)))
    points = []
    for row in u:
        point: dict[str, Any] = {}
        for key, q in zip(keys, row, strict=True):
            r = sample.ranges[key]
            if r.log:
                point[key] = float(math.exp(math.log(r.low) + q * (math.log(r.high) - math.log(r.low))))
            elif r.integer:
                point[key] = int(min(r.high, math.floor(r.low + q * (r.high - r.low + 1))))
            else:
                point[key] = float(r.low + q * (r.high - r.low))
        points.append(point)
    return points


def _designs(model: SpecModel) -> list[tuple[str, list[dict[str, Any]]]]:
    designs = []
    if model.grid:
        keys = list(model.grid)
        designs.append(("grid", [dict(zip(keys, combo, strict=True))
                                 for combo in itertools.product(*model.grid.values())]))
    if model.list_:
        n = len(next(iter(model.list_.values())))
        designs.append(("list", [{k: v[i] for k, v in model.list_.items()} for i in range(n)]))
    if model.sample is not None:
        designs.append(("sample", sample_design(model.sample)))
    return designs


def _resolve_file_keys(values: dict[str, Any], base_dir: Path) -> None:
    """A relative path of a key that names a file (``FILE_KEYS``), from the spec's folder."""
    for section, name in FILE_KEYS:
        key = f"{section}.{name}"
        value = values.get(key)
        if isinstance(value, str) and value and not Path(value).expanduser().is_absolute():
            values[key] = str(base_dir / value)


def _point_id(study: str, base_toml: str, overrides: dict[str, Any]) -> str:
    text = json.dumps({"scenario": study, "base": hashlib.sha256(base_toml.encode()).hexdigest(),
                       "overrides": overrides}, sort_keys=True, default=list)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def spec_from_dict(raw: dict[str, Any], source: str = "<dict>", base_dir: Path | None = None
                   ) -> SweepSpec:
    """Validate a parsed sweep spec and expand its points.

    Parameters
    ----------
    raw : dict
        Parsed TOML (module docstring).
    source : str
        Name of the origin, for messages.
    base_dir : Path, optional
        Folder a relative ``params`` path is relative to (default: the working folder).

    Returns
    -------
    SweepSpec

    Raises
    ------
    ParameterError
        Any invalid key or value, naming ``source`` and the key (a design's key as
        ``[grid] "scenario.seed"``); a point the parameter schema rejects, with its values.
    """
    from maglev.control.nmpc import PRESETS, get_preset

    try:
        model = SpecModel.model_validate(raw)
    except ValidationError as exc:
        raise ParameterError(_format(exc, source)) from None
    unknown = [c for c in model.controllers if c.lower() not in {k.lower() for k in PRESETS}]
    if unknown:
        raise ParameterError(f"{source}: invalid sweep spec\n  key controllers: unknown "
                             f"{', '.join(map(repr, unknown))}; known: {', '.join(PRESETS)}")
    controllers = tuple(dict.fromkeys(get_preset(c).name for c in model.controllers))
    params_path = None
    if model.params is not None:
        params_path = Path(model.params).expanduser()
        if not params_path.is_absolute() and base_dir is not None:
            params_path = base_dir / params_path
    base = load_params(params_path)
    fixed = dict(model.set)
    if model.duration is not None:
        fixed["scenario.duration"] = model.duration
    if base_dir is not None:
        _resolve_file_keys(fixed, base_dir)
    try:
        start = with_overrides(base, resolve(base, fixed), source=f"{source}: [set]")
    except ParameterError as exc:
        text = str(exc)
        raise ParameterError(text if text.startswith(source) else f"{source}: [set]: {text}") from None
    designs = _designs(model)
    if base_dir is not None:  # a file named in the spec is relative to the spec's folder
        for _, design in designs:
            for values in design:
                _resolve_file_keys(values, base_dir)
    swept: list[str] = []
    for _, design in designs:
        for key in design[0]:
            if key in fixed or key in swept:
                raise ParameterError(f"{source}: invalid sweep spec\n  key {key}: set in more than "
                                     "one of [set], [grid], [list], [sample]")
            swept.append(key)
    base_toml = params_to_toml(base)
    study = get_study(model.scenario)
    points: list[Point] = []
    for combo in itertools.product(*(design for _, design in designs)):
        values: dict[str, Any] = {}
        for part in combo:
            values.update(part)
        where = " ".join(f"[{name}]" for name, d in designs if any(k in values for k in d[0]))
        try:
            overrides = resolve(base, {**fixed, **values})
            params = with_overrides(base, overrides, source=f"{source}: {where} point {values}")
        except ParameterError as exc:
            text = str(exc)
            raise ParameterError(text if text.startswith(source) else
                                 f"{source}: {where} point {values}: {text}") from None
        points.append(Point(_point_id(model.scenario, base_toml, overrides), values, overrides,
                            params))
    if not designs:
        points = [Point(_point_id(model.scenario, base_toml, resolve(base, fixed)), {},
                        resolve(base, fixed), start)]
    return SweepSpec(source, study, controllers, base, tuple(swept), tuple(points),
                     model.save_runs)


def load_spec(path: str | Path) -> SweepSpec:
    """Load, validate and expand a sweep spec file.

    Parameters
    ----------
    path : path-like
        The TOML file (module docstring); a relative ``params`` inside it is relative to its folder.

    Raises
    ------
    ParameterError
        File missing or unreadable, not TOML, or any invalid key or value (naming file and key).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{path}: cannot read sweep spec ({exc})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML ({exc})") from None
    return spec_from_dict(raw, str(path), path.absolute().parent)
