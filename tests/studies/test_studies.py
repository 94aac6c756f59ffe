"""``run(study, controller)``: one path for every scenario, the scenario's settings all honoured."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from maglev.config import load_params, with_overrides
from maglev.sim.loop import StopReason
from maglev.studies import STUDIES, get_study, run

pytestmark = pytest.mark.acados  # the runs build C1M


@pytest.fixture(scope="module")
def params():
    return with_overrides(load_params(), {"magnet.kind": "ideal", "scenario.duration": 0.1})


def test_every_study_is_known_by_name():
    for name, study in STUDIES.items():
        assert get_study(name) is study and study.name == name
    with pytest.raises(ValueError, match="unknown scenario"):
        get_study("nope")


class _GapSpy:
    """Full state measurement, remembering the gap sensor's error."""

    def __init__(self) -> None:
        self.errors: list[float] = []
        self.labels = None

    def reset(self) -> None:
        self.errors.clear()

    def observe(self, t, measurement):
        self.errors.append(measurement["meas_s"] - measurement["s"])
        return np.array([measurement[name] for name in ("ds", "z1dot", "dI")])


def test_both_two_mass_studies_honour_sensors_and_delay(params):
    delayed = with_overrides(params, {"scenario.computation_delay": True})
    biased = with_overrides(params, {"sensors.gap.bias": 2e-4, "sensors.gap.noise_std": 0.0,
                                     "sensors.gap.resolution": 0.0,
                                     "estimation.method": "perfect"})  # the spy hands on true states
    for name in ("two-mass", "validation-two-mass"):
        plain = run(name, "C1M", params).dataset
        other = run(name, "C1M", delayed).dataset
        assert not np.array_equal(plain["voltage"].values, other["voltage"].values), name
        spy = _GapSpy()
        run(name, "C1M", biased, observer=spy)
        np.testing.assert_allclose(spy.errors, 2e-4, rtol=1e-9)


def test_file_and_attributes(params, tmp_path):
    r = run("validation-two-mass", "C1M", params, out_dir=tmp_path)
    assert r.path == tmp_path / "validation-two-mass_C1M.nc" and r.path.exists()
    a = r.dataset.attrs
    assert a["scenario"] == "validation-two-mass" and a["weights"] == "multibody-study"
    assert a["stop_status"] == StopReason.COMPLETE.name and a["complete"] == 1


def test_a_study_is_data(params):
    study = replace(STUDIES["two-mass"], name="two-mass-rate", guideway_rate_known=True)
    assert run(study, "C1M", params).dataset.attrs["scenario"] == "two-mass-rate"


@pytest.mark.parametrize("method", ["perfect", "ekf"])
def test_without_eddy_currents_plant_and_controller_have_the_papers_magnet(tmp_path, method):
    """``magnet.tau_eddy = 0``: the plant has the one-state magnet of eq. 3, the controllers use
    the same form whatever ``controller.electrical`` says, and a ride runs to its end, with the
    true states (no eddy-current observer is needed) or the Kalman filter."""
    from maglev.control import build_controller
    from maglev.magnet.factory import plant_magnet
    from maglev.magnet.ideal import QuasiStaticDynamics

    p = with_overrides(load_params(), {"magnet.tau_eddy": 0.0, "scenario.duration": 0.3,
                                       "controller.electrical": "eddy", "estimation.method": method})
    assert isinstance(plant_magnet(p), QuasiStaticDynamics)
    ctrl = build_controller("C1M", p, weights="two-mass-study-C1M")
    assert ctrl.spec.model.x_labels == ("ds", "z1dot", "dI")
    assert (ctrl.estimator is None) == (method == "perfect")
    r = run("two-mass", ctrl, p, out_dir=tmp_path)
    assert r.complete and r.path.exists()
    assert int(r.dataset.attrs["solver_failures"]) == 0


def test_plant_sensors_change_the_readings_and_not_the_filters():
    """``plant_sensors``: the readings come from the sensors given, the filter keeps the noise
    model of the parameter set, and the file records the sensors given. With the gap sensor's
    noise (10 um) taken out of the readings the filter's gap estimate wanders less about the
    truth (its error less its mean, the sensor's unobservable 10 um bias; C1M, 0.3 s on the EKF;
    only the gap's noise differs between the two rides; 4.6 against 8.1 um, asserted below 0.8)."""
    from maglev.config import SensorsParams
    from maglev.control import build_controller

    p = with_overrides(load_params(), {"scenario.duration": 0.3, "estimation.method": "ekf"})
    quiet = with_overrides(p, {"sensors.gap.noise_std": 0.0}).sensors

    def ride(plant_sensors):  # noqa: ANN001, ANN202
        ctrl = build_controller("C1M", p, weights="two-mass-study-C1M")
        r = run("two-mass", ctrl, p, plant_sensors=plant_sensors)
        assert r.complete
        d = r.dataset
        err = (d["est_gap_error"] - d["gap_error"]).values[d.time.values >= 0.1]
        return d, ctrl.estimator.ekf.R.copy(), float(np.std(err))  # less the sensor's bias

    d_file, R_file, err_file = ride(None)
    d_quiet, R_quiet, err_quiet = ride(quiet)
    np.testing.assert_array_equal(R_quiet, R_file)
    assert "plant_sensors" not in d_file.attrs
    assert SensorsParams.model_validate_json(d_quiet.attrs["plant_sensors"]) == quiet
    assert err_quiet < 0.8 * err_file
