"""The parameter loader: defaults valid and tagged, bad input rejected with a usable message."""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import pytest
import tomli_w
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

from maglev.config import ParameterError, ParameterSet, load_params, load_params_with_provenance
from maglev.config.parameter_set import params_to_toml


def _default_raw() -> dict:
    text = resources.files("maglev.data").joinpath("transrapid_like.toml").read_text()
    return tomllib.loads(text)


def _write(tmp_path, data: dict, name: str = "p.toml"):
    path = tmp_path / name
    path.write_text(tomli_w.dumps(data))
    return path


def test_default_set_loads_and_every_physical_value_is_tagged():
    params, tags = load_params_with_provenance()
    assert params.name == "transrapid-like"
    raw = _default_raw()
    for section, values in raw.items():
        if not isinstance(values, dict):
            continue
        for key, value in values.items():
            if isinstance(value, int | float) and not isinstance(value, bool):
                pytest.fail(f"{section}.{key} is a bare number in the default set (needs a tag)")
            if isinstance(value, dict) and "value" in value:
                tag = tags[f"{section}.{key}"]
                assert tag["provenance"] in ("source", "estimate", "derived")
                assert tag.get("unit") and tag.get("note"), f"{section}.{key} needs unit and note"


def test_suspension_constants_reproduce_f0_and_zeta():
    v = load_params().vehicle
    assert math.isclose(math.sqrt(v.c_k / v.m2) / (2 * math.pi), v.f0, rel_tol=1e-12)
    assert math.isclose(v.c_d / (2 * math.sqrt(v.c_k * v.m2)), v.zeta, rel_tol=1e-12)


def test_plain_numbers_and_round_trip(tmp_path):
    params = load_params()
    path = tmp_path / "plain.toml"
    path.write_text(params_to_toml(params))
    assert load_params(path) == params


@pytest.mark.parametrize(
    ("section", "key", "value", "expect"),
    [
        ("vehicle", "m1", -1.0, "vehicle.m1"),
        ("vehicle", "s_nom", 0.0, "vehicle.s_nom"),
        ("vehicle", "f0", 0.0, "vehicle.f0"),
        ("scenario", "speed", -5.0, "scenario.speed"),
        ("vehicle", "m2", float("nan"), "vehicle.m2"),
        ("vehicle", "m2", float("inf"), "vehicle.m2"),
        ("vehicle", "m1", "heavy", "vehicle.m1"),
        ("vehicle", "wheels", 4, "vehicle.wheels"),
        ("controller", "U_min", 500.0, "U_min must be < U_max"),
    ],
)
def test_bad_value_names_file_and_key(tmp_path, section, key, value, expect):
    raw = _default_raw()
    raw[section][key] = value
    path = _write(tmp_path, raw)
    with pytest.raises(ParameterError) as info:
        load_params(path)
    msg = str(info.value)
    assert str(path) in msg
    assert expect in msg


def test_range_is_named_in_message(tmp_path):
    raw = _default_raw()
    raw["vehicle"]["m1"] = -3.0
    with pytest.raises(ParameterError, match=r"> 0"):
        load_params(_write(tmp_path, raw))


def test_missing_file_and_broken_toml(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        load_params(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[vehicle\nm1 = 3")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_params(bad)


def test_bad_provenance_tag_rejected(tmp_path):
    raw = _default_raw()
    raw["vehicle"]["m1"] = {"value": 800.0, "provenance": "hearsay"}
    with pytest.raises(ParameterError, match="vehicle.m1.provenance"):
        load_params(_write(tmp_path, raw))


@pytest.mark.parametrize(
    ("section", "key", "value"),
    [
        ("vehicle", "m1", True),
        ("vehicle", "m1", "800"),
        ("vehicle", "n_sections", "3"),
        ("vehicle", "n_sections", 3.0),
        ("vehicle", "n_sections", False),
        ("scenario", "computation_delay", 1),
        ("scenario", "computation_delay", "true"),
        ("magnet", "kind", 1),
        ("controller", "U_max", "440"),
    ],
)
def test_booleans_and_strings_are_not_numbers(tmp_path, section, key, value):
    raw = _default_raw()
    raw[section][key] = value
    path = _write(tmp_path, raw)
    with pytest.raises(ParameterError) as info:
        load_params(path)
    assert str(path) in str(info.value) and f"{section}.{key}" in str(info.value)


def test_weight_entry_must_be_a_number(tmp_path):
    raw = _default_raw()
    raw["controller"]["weights"]["two-mass-study"]["Q"] = [True, 1.0, 1.0, 1.0, 1.0]
    with pytest.raises(ParameterError, match=r"controller\.weights\.two-mass-study\.Q\.0"):
        load_params(_write(tmp_path, raw))


@pytest.mark.parametrize(
    ("unit", "hint"),
    [("mm", "write this key in m (0.01 mm = 1e-05 m)"), ("furlongs", "write this key in m"),
     ("kg", "write this key in m")],
)
def test_unit_tag_other_than_the_si_unit_is_rejected(tmp_path, unit, hint):
    raw = _default_raw()
    raw["vehicle"]["s_nom"] = {"value": 0.010, "unit": unit}
    path = _write(tmp_path, raw)
    with pytest.raises(ParameterError) as info:
        load_params(path)
    msg = str(info.value)
    assert str(path) in msg and "vehicle.s_nom" in msg and hint in msg


@pytest.mark.parametrize(
    ("section", "key", "value", "unit"),
    [("vehicle", "zeta", 0.2, "-"), ("vehicle", "zeta", 0.2, ""), ("magnet", "resistance", 6.2, "ohm"),
     ("magnet", "pole_area", 0.025, "m2"), ("vehicle", "g", 9.81, "m/s^2"),
     ("vehicle", "n_sections", 3, "1")],
)
def test_si_unit_spellings_are_accepted(tmp_path, section, key, value, unit):
    raw = _default_raw()
    raw[section][key] = {"value": value, "unit": unit}
    assert getattr(getattr(load_params(_write(tmp_path, raw)), section), key) == value


def test_unit_on_a_dimensionless_or_text_key_is_rejected(tmp_path):
    raw = _default_raw()
    raw["vehicle"]["zeta"] = {"value": 0.2, "unit": "m"}
    raw["magnet"]["kind"] = {"value": "circuit", "unit": "kg"}
    with pytest.raises(ParameterError) as info:
        load_params(_write(tmp_path, raw))
    assert "vehicle.zeta" in str(info.value) and "magnet.kind" in str(info.value)


def test_every_shipped_unit_tag_is_the_si_unit():
    load_params()  # the shipped set passes its own unit check


def test_empty_weights_table_is_rejected(tmp_path):
    raw = _default_raw()
    raw["controller"]["weights"] = {}
    with pytest.raises(ParameterError, match=r"controller\.weights: the weights table is empty"):
        load_params(_write(tmp_path, raw))


def test_unknown_weight_preset_is_rejected_with_the_known_ones(tmp_path):
    raw = _default_raw()
    raw["controller"]["weights"] = {"two-mass-studdy": {"Q": [1.0] * 5}}
    path = _write(tmp_path, raw)
    with pytest.raises(ParameterError) as info:
        load_params(path)
    msg = str(info.value)
    assert str(path) in msg and "two-mass-studdy" in msg and "multibody-study" in msg


def test_redefining_one_weight_preset_keeps_the_other(tmp_path):
    raw = _default_raw()
    raw["controller"]["weights"] = {"two-mass-study": {"Q": [1.0, 2.0, 3.0, 4.0, 5.0]}}
    weights = load_params(_write(tmp_path, raw)).controller.weights
    assert weights["two-mass-study"].Q == (1.0, 2.0, 3.0, 4.0, 5.0)
    assert weights["multibody-study"] == load_params().controller.weights["multibody-study"]


# --- property: every outcome is a valid set or a clean ParameterError ---------------------------

_scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**6, max_value=10**6),
    st.text(max_size=8),
    st.booleans(),
    st.lists(st.floats(allow_nan=False), max_size=6),
)


@st.composite
def _mutated(draw):
    raw = _default_raw()
    sections = [k for k, v in raw.items() if isinstance(v, dict)]
    for _ in range(draw(st.integers(1, 4))):
        section = draw(st.sampled_from(sections))
        keys = list(raw[section]) + ["bogus_key"]
        key = draw(st.sampled_from(keys))
        if draw(st.booleans()):
            raw[section][key] = draw(_scalars)
        else:
            raw[section].pop(key, None)
    return raw


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(raw=_mutated())
def test_mutated_files_give_valid_set_or_clean_error(tmp_path, raw):
    path = tmp_path / "mutated.toml"
    try:
        path.write_text(tomli_w.dumps(raw))
    except (TypeError, ValueError):  # tomli_w cannot write NaN in some containers: not a loader case
        reject()
    try:
        params = load_params(path)
    except ParameterError as exc:
        msg = str(exc)
        assert str(path) in msg and "key " in msg
    else:
        assert isinstance(params, ParameterSet)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(max_size=200))
def test_random_text_gives_valid_set_or_clean_error(tmp_path, text):
    path = tmp_path / "random.toml"
    path.write_text(text)
    try:
        load_params(path)
    except ParameterError as exc:
        assert str(path) in str(exc)


def test_every_file_key_is_taken_from_the_parameter_files_folder(tmp_path, monkeypatch):
    """A relative path of a key that names a file (the magnet table, the ride map) is relative
    to the folder of the parameter file, not to the working directory; an absolute one stays."""
    from maglev.config import FILE_KEYS

    folder = tmp_path / "vehicle"
    folder.mkdir()
    (folder / "p.toml").write_text('[preview]\nvehicle_map_ride = "rides/first.nc"\n'
                                   '[magnet]\ntable_file = "/abs/mine.npz"\n')
    monkeypatch.chdir(tmp_path)
    p = load_params("vehicle/p.toml")
    assert p.preview.vehicle_map_ride == str(folder / "rides" / "first.nc")
    assert p.magnet.table_file == "/abs/mine.npz"
    assert ("preview", "vehicle_map_ride") in FILE_KEYS and ("magnet", "table_file") in FILE_KEYS
    assert load_params().preview.vehicle_map_ride == ""  # shipped: no map


def test_the_sensor_noise_has_its_own_seed_only_when_asked(tmp_path):
    p = load_params()
    assert p.scenario.sensor_seed is None and p.scenario.noise_seed == p.scenario.seed
    (tmp_path / "s.toml").write_text("[scenario]\nseed = 3\nsensor_seed = 9\n")
    q = load_params(tmp_path / "s.toml")
    assert (q.scenario.seed, q.scenario.noise_seed) == (3, 9)
    (tmp_path / "bad.toml").write_text("[scenario]\nsensor_seed = -1\n")
    with pytest.raises(ParameterError, match="scenario.sensor_seed"):
        load_params(tmp_path / "bad.toml")
