"""Fuzzing the ``maglev`` command with careless and hostile input: parameter files, magnet table
files, results files and options.

Every outcome is exit status 0, 1 (the run failed, its file written) or 2 (bad input, the message
names the file and, for parameter files, the key); never a traceback. The command runs in this
process (``maglev.cli.main``), so an uncaught exception fails the test with its traceback. No
example compiles a solver: the commands fuzzed stop at the input checks or need no solver.
"""

from __future__ import annotations

import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from cli_runner import run_cli
from hypothesis import HealthCheck, Phase, given, reject, settings
from hypothesis import strategies as st

from stub_controllers import LqrAsPreset

sys.path.insert(0, str(Path(__file__).parents[1] / "analysis"))
from synthetic_results import synthetic_dataset  # noqa: E402

import maglev.studies  # noqa: E402
from maglev.config import with_overrides  # noqa: E402


def fuzz(max_examples: int) -> settings:
    """Settings of every fuzz test: no deadline (first calls import modules), fixtures reused,
    no shrinking (a failure prints its example as drawn, at once)."""
    return settings(max_examples=max_examples, deadline=None,
                    phases=[Phase.explicit, Phase.reuse, Phase.generate],
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


def _flat(text: str) -> str:
    return " ".join(text.split())


def _names_file(text: str, path: Path) -> bool:
    """The message names ``path`` (rich may wrap a long path across lines)."""
    return str(path) in text or str(path) in text.replace("\n", "")


# --- parameter files ------------------------------------------------------------------------

def _default_raw() -> dict:
    return tomllib.loads(resources.files("maglev.data").joinpath("transrapid_like.toml")
                         .read_text(encoding="utf-8"))


_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**9, 10**9),
    st.booleans(), st.text(max_size=6), st.lists(st.floats(-1e6, 1e6), max_size=6),
    st.fixed_dictionaries({"value": st.floats(-1.0, 1e4)},
                          optional={"unit": st.sampled_from(["m", "mm", "kg", "1", "-", "furlongs",
                                                             "", "Ohm", "s"]),
                                    "provenance": st.sampled_from(["source", "guess"]),
                                    "note": st.text(max_size=5)}),
    st.dictionaries(st.text(min_size=1, max_size=5), st.integers(), max_size=2),
)


@st.composite
def parameter_files(draw) -> dict:
    raw = _default_raw()
    for _ in range(draw(st.integers(1, 4))):
        sections = [k for k, v in raw.items() if isinstance(v, dict)]
        if not sections:
            break
        choice = draw(st.sampled_from(["value", "drop", "weights", "section", "table"]))
        section = draw(st.sampled_from(sections))
        if choice in ("weights", "table") and section not in ("controller", "magnet"):
            choice = "value"
        if choice == "weights" and section == "controller":
            raw["controller"]["weights"] = draw(st.dictionaries(
                st.sampled_from(["two-mass-study", "multibody-study", "mine", ""]),
                st.fixed_dictionaries({"Q": st.lists(st.floats(-1, 1e5), max_size=6)},
                                      optional={"R": _values}), max_size=2))
        elif choice == "section":
            raw[section] = draw(_values)
        elif choice == "table" and section == "magnet":
            raw["magnet"].update(kind="table", table_file=draw(st.sampled_from(
                ["missing.npz", "", "../x.csv", "/"])))
        else:
            key = draw(st.sampled_from([*raw[section], "bogus_key"]))
            if choice == "drop":
                raw[section].pop(key, None)
            else:
                raw[section][key] = draw(_values)
    return raw


@fuzz(200)
@given(raw=parameter_files(), command=st.sampled_from(["check", "show"]))
def test_parameter_files(tmp_path, raw, command):
    path = tmp_path / "fuzz.toml"
    try:
        path.write_text(tomli_w.dumps(raw))
    except (TypeError, ValueError):  # not writable as TOML: not a loader case
        reject()
    code, text = run_cli("params", command, path)
    assert code in (0, 2), text
    if code == 2:
        assert _names_file(text, path) and "key " in text, text
        assert "Traceback" not in text


@fuzz(100)
@given(data=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(str.encode)))
def test_parameter_files_of_random_bytes(tmp_path, data):
    path = tmp_path / "random.toml"
    path.write_bytes(data)
    code, text = run_cli("params", "check", path)
    assert code in (0, 2), text
    if code == 2:
        assert _names_file(text, path), text


# --- magnet table files ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def coarse_table():
    from maglev.config import load_params
    from maglev.magnet.tables import generate_tables

    p = load_params()
    t = generate_tables(p.magnet, p.vehicle)
    return {"s": t.s[::12], "I": t.I[::10], "F": t.F[::12, ::10], "psi": t.psi[::12, ::10],
            "psi_I": t.psi_I[::12, ::10], "psi_s": t.psi_s[::12, ::10]}


@st.composite
def table_damage(draw) -> list[tuple]:
    steps = []
    for _ in range(draw(st.integers(0, 3))):
        kind = draw(st.sampled_from(["value", "drop", "shape", "resistance", "scale"]))
        key = draw(st.sampled_from(["s", "I", "F", "psi", "psi_I", "psi_s"]))
        steps.append((kind, key, draw(st.floats(allow_nan=True, allow_infinity=True)),
                      draw(st.integers(0, 10**6))))
    return steps


def _damaged(table: dict, steps: list[tuple]) -> dict:
    a = {k: np.array(v, dtype=float) for k, v in table.items()}
    for kind, key, x, k in steps:
        if kind == "value" and key in a:
            a[key].flat[k % a[key].size] = x
        elif kind == "drop":
            a.pop(key, None)
        elif kind == "shape" and key in a:
            a[key] = a[key][..., : max(1, a[key].shape[-1] - 1 - k % 3)]
        elif kind == "resistance":
            a["resistance"] = np.array(x)
        elif kind == "scale" and key in a:
            a[key] = a[key] * x
    return a


@fuzz(150)
@given(steps=table_damage(), form=st.sampled_from(["npz", "csv", "truncated", "empty"]),
       cut=st.floats(0.0, 1.0))
def test_magnet_table_files(tmp_path, coarse_table, steps, form, cut):
    a = _damaged(coarse_table, steps)
    if form == "csv":
        path = tmp_path / "fuzz.csv"
        if {"s", "I", "F", "psi"} <= set(a) and a["F"].shape == (a["s"].size, a["I"].size) \
                and a["psi"].shape == a["F"].shape:
            S, II = np.meshgrid(a["s"], a["I"], indexing="ij")
            cols = np.column_stack([S.ravel(), II.ravel(), a["F"].ravel(), a["psi"].ravel()])
            np.savetxt(path, cols, delimiter=",", header="s,I,F,psi", comments="")
        else:
            path.write_text("s,I,F\n1,2\n")
    else:
        path = tmp_path / "fuzz.npz"
        np.savez(path, **a)
        data = path.read_bytes()
        if form == "truncated":
            path.write_bytes(data[: int(cut * len(data))])
        elif form == "empty":
            path.write_bytes(b"")
    code, text = run_cli("magnet", "import", path)
    assert code in (0, 2), text
    if code == 2:
        assert _names_file(text, path), text


# --- results files --------------------------------------------------------------------------

# no NUL in text: an HDF5 string attribute cannot hold one (h5py refuses to write it), so no
# results file carries one and the damage is not a file anyone could hand over
_attr_values = st.one_of(st.floats(allow_nan=True), st.integers(-5, 5),
                         st.text(st.characters(exclude_characters="\x00"), max_size=5))


@st.composite
def results_damage(draw) -> list[tuple]:
    steps = []
    for _ in range(draw(st.integers(0, 3))):
        kind = draw(st.sampled_from(["samples", "nan", "text", "drop", "attr", "del-attr"]))
        steps.append((kind, draw(st.sampled_from(["gap", "gap_error", "z2ddot", "solve_time",
                                                  "solver_status", "voltage"])),
                      draw(st.sampled_from(["controller", "speed_mps", "duration_s", "complete",
                                            "params_toml", "controller_config", "f0_hz",
                                            "solver_failures", "wall_s"])),
                      draw(_attr_values), draw(st.integers(0, 2100))))
    return steps


def _results(steps: list[tuple], controller: str, seed: int):
    ds = synthetic_dataset(controller, duration=1.0, seed=seed)
    for kind, var, attr, value, k in steps:
        n = ds.sizes["time"]
        if kind == "samples":
            ds = ds.isel(time=slice(0, k % (n + 1)))
        elif kind == "nan" and var in ds and n:
            ds[var].values[k % n] = np.nan if ds[var].dtype.kind == "f" else 0
        elif kind == "text" and var in ds:
            ds[var] = ("time", np.array(["x"] * n))
        elif kind == "drop" and var in ds:
            ds = ds.drop_vars(var)
        elif kind == "attr":
            ds.attrs[attr] = value
        elif kind == "del-attr":
            ds.attrs.pop(attr, None)
    return ds


@fuzz(25)
@given(runs=st.lists(st.tuples(results_damage(), st.sampled_from(["C1M", "C2M", "C2ML"])),
                     min_size=1, max_size=3))
def test_results_files(tmp_path, runs):
    paths = []
    for i, (steps, controller) in enumerate(runs):
        path = tmp_path / f"run{i}.nc"
        _results(steps, controller, i).to_netcdf(path, engine="h5netcdf")
        paths.append(path)
    code, text = run_cli("report", *paths, "--out", tmp_path / "report")
    assert code in (0, 2), text
    if code == 2:
        assert any(_names_file(text, p) for p in paths) or "results disagree" in text, text
    else:
        assert (tmp_path / "report" / "report.html").is_file()


@fuzz(30)
@given(data=st.binary(max_size=300))
def test_results_files_of_random_bytes(tmp_path, data):
    path = tmp_path / "random.nc"
    path.write_bytes(data)
    code, text = run_cli("report", path, "--out", tmp_path / "report")
    assert code == 2 and _names_file(text, path), text


# --- options ----------------------------------------------------------------------------------

_tokens = st.one_of(
    st.sampled_from(["--duration", "--seed", "--controller", "--controllers", "--out", "--params",
                     "--overwrite", "--json", "--note", "--bogus", "-x", "--", "--help"]),
    st.sampled_from(["0", "-1", "0.05", "nan", "inf", "1e9", "abc", "", "C1M", "c2m", "C9X",
                     "C1M,,C2M", "two-mass", "validation-two-mass", "multibody-nope"]),
    st.text(alphabet="abc-_.,/ 0123456789", max_size=8),
)


_REAL_RUN = maglev.studies.run


def _quick_run(study, controller, params=None, **kw):  # noqa: ANN001, ANN202
    """``run`` with the LQR stand-in and a few samples: no solver is built."""
    params = with_overrides(params, {"magnet.kind": "ideal", "scenario.duration": 0.02})
    return _REAL_RUN(study, LqrAsPreset(controller, params), params, **kw)


@st.composite
def command_lines(draw) -> list[str]:
    head = draw(st.sampled_from([["params", "check"], ["params", "show"], ["params", "template"],
                                 ["run"], ["run", "two-mass"], ["report"], ["magnet", "import"],
                                 ["reproduce"], ["bogus"]]))
    return head + draw(st.lists(_tokens, max_size=6))


@fuzz(80)
@given(argv=command_lines())
def test_command_lines(tmp_path, monkeypatch, argv):
    monkeypatch.setattr(maglev.studies, "run", _quick_run)
    monkeypatch.chdir(tmp_path)  # default output folders land here
    code, text = run_cli(*argv)
    assert code in (0, 1, 2), text
    assert "Traceback" not in text
