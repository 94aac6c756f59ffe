"""The loops hand each unit its horizon: the two-mass loop from a map, the multibody loop from the
units ahead, the worker pipe keeps the preview, and a preview that cannot work fails before
anything is built."""

from __future__ import annotations

import numpy as np
import pytest

from maglev.config import load_params, with_overrides
from maglev.guideway.bending import GirderBending
from maglev.guideway.preview import MapPreview, VehiclePreview
from maglev.guideway.profile import GuidewayProfile, guideway_profile
from maglev.magnet.factory import plant_magnet
from maglev.sim.multibody.control import ESTIMATE_LABELS, STAT_LABELS, _pack, _unpack
from maglev.sim.multibody.loop import run_multibody_loop
from maglev.sim.multibody.plant import MultibodyPlant
from maglev.sim.two_mass.loop import LoopOptions, run_closed_loop
from maglev.sim.two_mass.plant import TwoMassPlant
from maglev.studies import run
from maglev.vehicle.multibody.model import multibody_vehicle

PARAMS = with_overrides(load_params(), {"magnet.kind": "ideal", "scenario.duration": 0.05})
TAU = np.arange(51) * 1e-3


class _HoldVoltage:
    """Stands in for a controller: holds a fixed voltage and keeps every preview it is given."""

    def __init__(self, U: float, labels: tuple[str, ...]) -> None:
        self.U, self.state_labels, self.previews = U, labels, []
        self.last_stats = {"status": 0, "sqp_iter": 0, "time_tot": 0.0, "wall": 0.0,
                           "fallback": False}

    def step(self, t, x, p, preview=None):
        self.previews.append((t, p.copy(), None if preview is None else preview.copy()))
        return self.U


def test_two_mass_loop_hands_the_controller_the_map_ahead_of_its_track_position():
    prof = guideway_profile(PARAMS, length=100.0)
    magnet = plant_magnet(PARAMS)
    plant = TwoMassPlant(PARAMS.vehicle, magnet, PARAMS.controller.delta, 10)
    I_nom = float(np.squeeze(magnet.holding_current(PARAMS.vehicle.s_nom, PARAMS.vehicle.load)))
    ctrl = _HoldVoltage(magnet.resistance * I_nom, ("ds", "dz2", "z1dot", "z2dot", "dI"))
    v = PARAMS.scenario.speed
    opts = LoopOptions(duration=0.02, speed=v, s_nom=PARAMS.vehicle.s_nom, I_nom=I_nom)
    _, outcome = run_closed_loop(plant, ctrl, prof, opts, preview=MapPreview(prof, TAU, v))
    assert outcome.samples == 20
    for t, p, P in ctrl.previews:
        assert P.shape == (51, 2)
        assert P[0, 0] == p[0]  # anchored at the loop's own d_gw
        np.testing.assert_allclose(P[:, 0], prof.d_gw(v * t + v * TAU), rtol=0, atol=1e-12)


class _PreviewBank:
    """Stands in for the controller bank: holds the voltages, keeps every preview, and says each
    unit's controller used ``scale`` times the loop's d_gw (an estimate with its own error); no
    estimator runs (its columns NaN, as under perfect measurement)."""

    def __init__(self, plant, params, scale=1.0):
        self.I_nom = np.full(plant.n_units, plant.magnet.holding_current(plant.s_nom,
                                                                         params.vehicle.load))
        self.U = plant.magnet.resistance * self.I_nom
        self.scale, self.previews = scale, []

    def step(self, t, meas, p, preview=None):
        self.previews.append((t, p.copy(), preview.copy()))
        stats = np.zeros((p.shape[0], len(STAT_LABELS)))
        stats[:, STAT_LABELS.index("guideway")] = self.scale * p[:, 0]
        stats[:, [STAT_LABELS.index(k) for k in ESTIMATE_LABELS]] = np.nan
        return self.U.copy(), stats


def _rigid_bending_plant(**overrides):
    params = with_overrides(PARAMS, {"guideway.bending_amplitude": 1e-3, **overrides})
    prof = GuidewayProfile(GirderBending(params.guideway.span, 1e-3), None)
    plant = MultibodyPlant(multibody_vehicle(params), plant_magnet(params), params, 10,
                           flexible=False, profile=prof)
    return params, prof, plant


def test_multibody_loop_tells_the_store_the_guideway_the_controllers_used():
    # the store learns what the bank says each unit's controller used (its estimator's d_gw),
    # not the true d_gw: with every "estimate" twice the truth, the increments ahead double
    params, prof, plant = _rigid_bending_plant()
    bank = _PreviewBank(plant, params, scale=2.0)
    v = params.scenario.speed
    run_multibody_loop(plant, bank, 0.03, preview=VehiclePreview(TAU, v))
    t, p, P = bank.previews[19]
    X = plant.track_positions(t)
    truth = prof.d_gw(X[10] + v * TAU) - prof.d_gw(X[10])
    np.testing.assert_allclose(P[10, :, 0] - P[10, 0, 0], 2.0 * truth, rtol=0, atol=2e-5)
    assert np.abs(truth).max() > 1e-4  # the girder bends over the horizon: the test can fail


def test_multibody_loop_hands_each_unit_what_the_units_ahead_passed():
    params, prof, plant = _rigid_bending_plant()
    n = plant.n_units
    bank = _PreviewBank(plant, params)
    v = params.scenario.speed
    rec, _, _ = run_multibody_loop(plant, bank, 0.03, preview=VehiclePreview(TAU, v))
    assert rec.n >= 20
    t, p, P = bank.previews[19]
    assert P.shape == (n, 51, 2)
    np.testing.assert_array_equal(P[:, 0, 0], p[:, 0])
    assert np.all(P[0, :, 1] == 0.0)  # the front unit: nothing ahead, the paper's constant
    X = plant.track_positions(t)
    # unit 10 sits 15.5 m behind the front one: its whole 8.3 m horizon was passed in these 20 ms
    # by the units ahead; the reports, 0.167 m apart, are joined linearly: exact to 2e-7 m on the
    # smooth girder, 1e-5 m next to a support, where the bending line kinks
    err = np.abs(P[10, :, 0] - prof.d_gw(X[10] + v * TAU))
    assert err.max() < 1e-5 and np.median(err) < 2e-7
    # the second section's units have their whole horizon too
    assert np.all(np.abs(P[16:, :-1, 1]) > 0)


def test_worker_messages_keep_measurements_parameters_and_preview():
    # a plain preview has two columns per node, a shared body's four (its local part), five with
    # the gap offset of the felt part that has arrived
    rng = np.random.default_rng(0)
    meas, p = rng.normal(size=(3, 5)), rng.normal(size=(3, 2))
    for preview in (None, *(rng.normal(size=(3, 51, c)) for c in (2, 4, 5))):
        t, m2, p2, P2 = _unpack(np.frombuffer(_pack(0.25, meas, p, preview), dtype=float), 3)
        assert t == 0.25
        np.testing.assert_array_equal(m2, meas)
        np.testing.assert_array_equal(p2, p)
        assert (P2 is None) if preview is None else np.array_equal(P2, preview)


def test_a_vehicle_preview_on_one_unit_fails_before_any_solver_is_built():
    with pytest.raises(ValueError, match="needs units ahead"):
        run("two-mass", "C2M", PARAMS, preview="vehicle")


def test_a_map_of_flexible_girders_fails_before_any_solver_is_built():
    with pytest.raises(ValueError, match="flexible girders"):
        run("multibody", "C2M", PARAMS, preview="map", n_workers=0)


@pytest.mark.acados
def test_a_two_mass_study_with_a_map_preview_is_its_own_labelled_file(tmp_path, private_cache):
    r = run("two-mass", "C2M", with_overrides(PARAMS, {"scenario.duration": 0.2}),
            out_dir=tmp_path, preview="map")
    assert r.complete and r.path.name == "two-mass_C2M+map.nc"
    assert r.dataset.attrs["preview"] == "map"
    assert r.dataset.attrs["run_label"] == "C2M + map preview"
    gap = r.dataset["gap"].values
    assert np.all((gap > 0.005) & (gap < 0.015))


def test_under_perfect_measurement_a_rate_store_is_told_the_true_rates():
    # no estimator (the estimate columns NaN): each unit reports the true d_gw_dot at its magnet,
    # and unit 10's horizon, integrated from those rates, is the girder ahead
    params, prof, plant = _rigid_bending_plant(**{"estimation.method": "perfect"})
    bank = _PreviewBank(plant, params)
    v = params.scenario.speed
    run_multibody_loop(plant, bank, 0.03, preview=VehiclePreview(TAU, v, reports="rate"))
    t, p, P = bank.previews[19]
    X = plant.track_positions(t)
    truth = prof.d_gw(X[10] + v * TAU) - prof.d_gw(X[10])
    assert np.abs(truth).max() > 1e-4  # the girder bends over the horizon: the test can fail
    # rates 0.167 m apart joined linearly and integrated: a few um over the 8.3 m, the kink of
    # the bending line at a support included
    np.testing.assert_allclose(P[10, :, 0] - P[10, 0, 0], truth, rtol=0, atol=1e-5)


@pytest.mark.acados
@pytest.mark.parametrize(("body", "felt_mean"), [("own", 0), ("shared", 0), ("shared", 40)])
def test_a_multibody_ride_with_the_vehicle_preview_stays_levitated(tmp_path, private_cache, body,
                                                                  felt_mean):
    params = with_overrides(PARAMS, {"scenario.duration": 0.1, "preview.vehicle_body": body,
                                     "preview.vehicle_felt_mean": felt_mean})
    r = run("multibody", "C2M-RTI", params, out_dir=tmp_path, preview="vehicle", n_workers=0)
    assert r.complete and r.path.name == "multibody_C2M-RTI+vehicle.nc"
    gap = r.dataset["gap"].values
    assert np.all((gap > 0.005) & (gap < 0.015))
    assert int(r.dataset.attrs["solver_failures"]) == 0


@pytest.mark.acados
@pytest.mark.parametrize(("reports", "estimate"), [("position", "est_d_gw"),
                                                   ("rate", "est_d_gw_dot")])
def test_with_the_ekf_the_vehicle_preview_learns_the_units_estimates(private_cache, reports,
                                                                     estimate):
    # [estimation] method = "ekf" (the default): what the store is told each sample is every
    # unit's estimated guideway (recorded as est_d_gw), or its estimated rate (est_d_gw_dot),
    # not the truth at its magnet
    from maglev.sim.multibody.control import controller_bank
    from maglev.studies.run import build_multibody_plant
    from maglev.studies.study import STUDIES

    assert PARAMS.estimation.method == "ekf"
    plant = build_multibody_plant(PARAMS, "multibody")
    bank = controller_bank(PARAMS, ["C2M-RTI"] * plant.n_units, STUDIES["multibody"].weights,
                           n_workers=0)

    class Spy(VehiclePreview):
        told, guideway = [], []

        def report(self, X, d_est, guideway=None):
            self.told.append(np.array(d_est, dtype=float))
            self.guideway.append(np.array(guideway, dtype=float))
            super().report(X, d_est, guideway)

    spy = Spy(bank.node_times, PARAMS.scenario.speed, reports=reports)
    rec, outcome, _ = run_multibody_loop(plant, bank, 0.02, preview=spy)
    assert outcome.complete and len(spy.told) == rec.n == 20
    told = np.array(spy.told)
    est, true = rec.unit[estimate][:rec.n], rec.unit["d_gw"][:rec.n]
    margin = 1e-5  # [m]: the filter starts from d_gw = 0, the girder sags
    if reports == "rate":  # [m/s]: it starts from d_gw_dot = 0 while the girder moves
        true, margin = np.gradient(true, PARAMS.controller.delta, axis=0), 1e-3
    assert np.all(np.isfinite(est))
    np.testing.assert_allclose(told, est, rtol=1e-6, atol=1e-12)  # the estimates are float32
    # the guideway each controller used (for the gap offsets of the felt part): the estimate
    np.testing.assert_allclose(np.array(spy.guideway), rec.unit["est_d_gw"][:rec.n], rtol=1e-6,
                               atol=1e-12)
    assert np.abs(told - true).max() > margin


@pytest.fixture(scope="module")
def earlier_ride(tmp_path_factory, private_cache):
    """An 80 ms ride of the 48-unit vehicle without preview, on its own sensor noise (seed 2):
    the earlier ride a ride map is made of."""
    params = with_overrides(PARAMS, {"scenario.duration": 0.08, "scenario.sensor_seed": 2})
    r = run("multibody", "C2M-RTI", params, out_dir=tmp_path_factory.mktemp("earlier"),
            n_workers=0)
    assert r.complete
    return r.path


def _map_params(path, **more):
    return with_overrides(PARAMS, {"controller.preview": "vehicle",
                                   "preview.vehicle_map_ride": str(path),
                                   "preview.vehicle_map_units": 6, **more})


@pytest.mark.acados
def test_the_front_units_ride_on_the_map_of_an_earlier_ride(earlier_ride):
    """The six front-most units know their whole horizon from the first sample, read from the
    earlier ride's record of their own filters' rate estimates (80 ms of it: this ride's 20 ms
    and the 50 ms horizon); after 20 ms no unit behind them knows any of it yet (the units
    ahead have passed 3.3 m of the 8.3 m it needs)."""
    from maglev.sim.multibody.control import controller_bank
    from maglev.studies.run import build_multibody_plant, preview_source, ride_map
    from maglev.studies.study import STUDIES
    from maglev.vehicle.multibody.layout import body_shapes

    params = _map_params(earlier_ride)
    plant = build_multibody_plant(params, "multibody")
    lay = plant.vehicle.layout
    front_map = ride_map(params, lay.x_magnet)
    bank = controller_bank(params, ["C2M-RTI"] * plant.n_units, STUDIES["multibody"].weights,
                           n_workers=0)
    preview = preview_source(params, bank.node_times, profile=None, flexible=True,
                             n_units=plant.n_units, extent=float(np.ptp(lay.x_magnet)),
                             body_shapes=body_shapes(lay, params.multibody.coupling),
                             ride_map=front_map)
    assert preview.ride_map is front_map and preview.map_units == 6
    rec, outcome, _ = run_multibody_loop(plant, bank, 0.02, preview=preview)
    bank.close()
    assert outcome.complete
    front = preview.map_readers(plant.track_positions(0.0))
    assert front.sum() == 6 and front[:6].all()  # unit 0 rides in front
    np.testing.assert_array_equal(preview.known_nodes, np.where(front, TAU.size, 0))
    gap = rec.unit["gap"][:rec.n]
    assert np.all((gap > 0.005) & (gap < 0.015))


@pytest.mark.acados
@pytest.mark.parametrize(("change", "message"), [
    ({"scenario.sensor_seed": 2}, "same sensor noise"),
    ({"scenario.seed": 5}, "another line"),
    ({"guideway.bending_amplitude": 2e-3}, r"another line \(\[guideway\] bending_amplitude"),
    ({"scenario.speed": 100.0}, "m/s"),
])
def test_a_ride_map_of_another_ride_fails_naming_the_file_and_the_key(earlier_ride, change,
                                                                      message):
    from maglev.config import ParameterError
    from maglev.studies.run import build_multibody_plant, ride_map

    params = _map_params(earlier_ride, **change)
    x = build_multibody_plant(params, "multibody").vehicle.layout.x_magnet
    with pytest.raises(ParameterError, match=message) as info:
        ride_map(params, x)
    assert str(info.value).startswith(f"{earlier_ride}: [preview] vehicle_map_ride: ")


def test_a_missing_or_foreign_ride_map_fails_before_anything_is_built(tmp_path):
    import xarray as xr

    from maglev.config import ParameterError
    from maglev.studies.run import ride_map

    x = np.zeros(48)
    with pytest.raises(ParameterError, match="no such file"):
        ride_map(_map_params(tmp_path / "none.nc"), x)
    (tmp_path / "text.nc").write_text("not a results file")
    with pytest.raises(ParameterError, match="cannot read it as a results file"):
        ride_map(_map_params(tmp_path / "text.nc"), x)
    xr.Dataset({"gap": (("time",), np.zeros(3))}, attrs={"scenario": "two-mass"}).to_netcdf(
        tmp_path / "two.nc", engine="h5netcdf")
    with pytest.raises(ParameterError, match="multibody study is needed"):
        ride_map(_map_params(tmp_path / "two.nc"), x)
    assert ride_map(with_overrides(_map_params(tmp_path / "two.nc"),
                                   {"controller.preview": "none"}), x) is None
