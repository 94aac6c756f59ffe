"""``run(study, controller)``: the one path from a study and a controller to a results file.

Every scenario (the two-mass study, the multibody study, both sides of the validation, the
benchmarks' rides) goes through ``run``: it builds the plant the study names, the controller (or
takes a built one), runs the closed loop and writes ``<out_dir>/<study>_<controller>.nc``, even
when the run stops early (``complete = 0``, the reason in ``stop_reason``, its ``StopReason`` name
in ``stop_status``). With a guideway preview (``controller.preview`` of the parameters, or the
``preview`` argument) other than ``none`` the file is ``<study>_<controller>+<preview>.nc`` and
the run is labelled ``<controller> + <preview> preview`` in reports; ``preview_source`` builds
the source the loop asks each sample. A programming error inside the loop is raised after the file is written
(``throw=False`` keeps it in ``RunResult.outcome.error`` instead).
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from maglev._util.atomic import AtomicWriteError
from maglev.config import (
    ParameterError,
    ParameterSet,
    SensorsParams,
    load_params,
    params_to_toml,
    with_overrides,
)
from maglev.guideway.profile import GuidewayProfile, guideway_profile
from maglev.magnet.factory import plant_magnet
from maglev.sim.loop import LoopOutcome, Observer, ProgressLog, plant_parameters, plant_substeps
from maglev.sim.results import provenance_attrs, write_dataset_atomic
from maglev.studies.study import Study, get_study

log = logging.getLogger(__name__)

Progress = Callable[[int, int, float], None]


@dataclass
class RunResult:
    """What one run gave.

    Attributes
    ----------
    study : Study
    controller : str
        Controller preset name.
    outcome : LoopOutcome
        ``status`` (a ``StopReason``), ``message``, samples, wall time.
    dataset : xarray.Dataset
        The recorded samples and attributes (as written to ``path``).
    path : Path or None
        The results file (None when no ``out_dir`` was given).
    """

    study: Study
    controller: str
    outcome: LoopOutcome
    dataset: xr.Dataset
    path: Path | None

    @property
    def complete(self) -> bool:
        """True when the run reached its end."""
        return self.outcome.complete


def run(study: str | Study, controller, params: ParameterSet | None = None, *,  # noqa: ANN001
        out_dir: str | Path | None = None, progress: Progress | None = None,
        on_ready: Callable[[float], None] | None = None, n_workers: int = 2,
        observer: Observer | None = None, throw: bool = True, overwrite: bool = True,
        preview: str | None = None, plant_sensors: SensorsParams | None = None) -> RunResult:
    """Run ``controller`` through ``study`` on ``params``.

    Parameters
    ----------
    study : str or Study
        A name of ``STUDIES`` or a ``Study``.
    controller : str or controller object
        A preset name (built with the study's weights), or, for a two-mass study, a built
        controller (``step``, ``state_labels``, ``last_stats``, ``spec``).
    params : ParameterSet, optional
        Default: the shipped set. Duration, speed, seed and delay come from its ``scenario``,
        the sensor models from ``sensors``.
    out_dir : path-like, optional
        Where ``<study>_<controller>.nc`` goes; None writes no file.
    progress : callable, optional
        ``progress(k, n, wall_s)`` every 100 samples; may raise KeyboardInterrupt (the run then
        stops and the file is written, marked incomplete). Default: a log line (INFO, logger
        ``maglev.sim.loop``) every few seconds with the ETA (``maglev.sim.loop.ProgressLog``).
    on_ready : callable, optional
        Multibody: called with the controllers' build time [s] once they are ready.
    n_workers : int
        Multibody: controller worker processes (0: all in this process).
    observer : Observer, optional
        Two-mass: measurement -> controller state (default: full state measurement).
    throw : bool
        Re-raise an exception from inside the loop (after writing the file); default True.
    overwrite : bool
        Replace an existing results file (default). With False an existing file is kept and
        ``AtomicWriteError`` is raised, its ``kept`` naming where this run's data went and its
        ``result`` holding this ``RunResult``.
    preview : {"none", "vehicle", "map"}, optional
        Guideway preview of the controllers (default ``params.controller.preview``): ``vehicle``
        (multibody: from the units ahead), ``map`` (a stored map with the ``[preview]`` error;
        rigid profiles only), ``none`` (the paper's constant guideway).
    plant_sensors : SensorsParams, optional
        The sensors the readings come from, default ``params.sensors``, which the filters are
        always designed for: a sensor worse or better than its filter believes (e.g. one sensor's
        noise taken out to see where it goes). Recorded in the attribute ``plant_sensors``.

    Returns
    -------
    RunResult
    """
    study = get_study(study)
    params = load_params() if params is None else params
    if preview is not None and preview != params.controller.preview:
        params = with_overrides(params, {"controller.preview": preview}, source="preview")
    if progress is None:
        progress = ProgressLog(f"{study.name} {getattr(controller, 'name', controller)}",
                               params.controller.delta)
    if study.vehicle == "two_mass":
        result = _run_two_mass(study, controller, params, progress, observer, plant_sensors)
    elif study.vehicle == "multibody":
        if not isinstance(controller, str):
            raise TypeError("a multibody study builds its 48 controllers itself: pass a preset name")
        result = _run_multibody(study, controller, params, progress, on_ready, n_workers,
                                plant_sensors)
    else:
        raise ValueError(f"unknown vehicle {study.vehicle!r} of study {study.name!r}")
    if plant_sensors is not None:
        result.dataset.attrs["plant_sensors"] = plant_sensors.model_dump_json()
    _log_run_end(result)
    if out_dir is not None:
        target = Path(out_dir) / f"{study.name}_{run_name(result.controller, params.controller.preview)}.nc"
        try:
            result.path = write_dataset_atomic(result.dataset, target, replace=overwrite)
        except AtomicWriteError as exc:
            result.path = exc.kept
            exc.result = result  # the run itself, for callers that go on
            raise
    if throw and result.outcome.error is not None:
        raise result.outcome.error
    return result


def run_name(controller: str, preview: str) -> str:
    """``controller``, or ``controller+<preview>`` with a guideway preview other than ``none``:
    the controller part of a results file's name."""
    return controller if preview == "none" else f"{controller}+{preview}"


def check_preview(params: ParameterSet, *, flexible: bool, n_units: int) -> None:
    """ValueError when ``controller.preview`` cannot work on this plant (before anything is
    built): ``vehicle`` needs units ahead, ``map`` a rigid profile."""
    source = params.controller.preview
    if source == "vehicle" and n_units < 2:
        raise ValueError("controller.preview = 'vehicle' needs units ahead; a single unit (the "
                         "two-mass study) has none: use 'map'")
    if source == "map" and flexible:
        raise ValueError("controller.preview = 'map' stores a rigid profile, but this study rides "
                         "flexible girders deflecting under the vehicle: use 'vehicle'")


def ride_map(params: ParameterSet, x_units: np.ndarray):  # noqa: ANN201
    """The ride map of ``[preview] vehicle_map_ride`` for a vehicle preview, None without one.

    The file is a results file of an earlier ride (``maglev reproduce multibody``) of the same
    vehicle at the same speed on the same line: the same number of units at the same places
    (``unit_x``), the same speed, seed and ``[guideway]`` section. The map holds what its units'
    filters estimated (``est_d_gw_dot``, or ``est_d_gw`` with ``vehicle_reports =
    "position"``; the true ``d_gw`` where the ride measured perfectly), smoothed as
    ``guideway.preview.RideMap`` says over ``vehicle_smoothing`` and ``vehicle_rate_mean``
    samples, read ``map_misalignment`` ahead. Its error is that of the earlier ride's
    estimates; ``map_noise_std`` and ``map_offset`` are for the map of a rigid profile.

    Parameters
    ----------
    params : ParameterSet
        ``controller.preview``, ``[preview]``, ``scenario.speed`` and ``seed``, ``[guideway]``.
    x_units : numpy.ndarray, shape (n,)
        The magnets' positions in the vehicle [m] (``layout.x_magnet``).

    Returns
    -------
    guideway.preview.RideMap or None

    Raises
    ------
    ParameterError
        Naming the file and the key, when the file cannot be read or is not a ride of this
        vehicle on this line.
    """
    from maglev.guideway.preview import RideMap

    pv = params.preview
    if params.controller.preview != "vehicle" or not pv.vehicle_map_ride:
        return None
    where = f"{pv.vehicle_map_ride}: [preview] vehicle_map_ride"
    if not Path(pv.vehicle_map_ride).is_file():
        raise ParameterError(f"{where}: no such file")
    x_units = np.asarray(x_units, dtype=float).ravel()
    rates = pv.vehicle_reports == "rate"
    try:
        ds = xr.open_dataset(pv.vehicle_map_ride, engine="h5netcdf")
    except (OSError, ValueError) as exc:
        raise ParameterError(f"{where}: cannot read it as a results file of the multibody study "
                             f"({type(exc).__name__}: {exc})") from None
    with ds:
        problem = _map_ride_problem(ds, params, x_units)
        if problem:
            raise ParameterError(f"{where}: {problem}")
        name = "est_d_gw_dot" if rates else "est_d_gw"
        if name not in ds or "d_gw" not in ds:
            raise ParameterError(f"{where}: the results file has no {name} and d_gw per unit")
        t = ds["time"].values.astype(float)
        speed = float(ds.attrs["speed_mps"])
        est = ds[name].values.astype(float)
        if not np.isfinite(est).any():  # a ride on perfect measurement: the truth
            d = ds["d_gw"].values.astype(float)
            est = np.gradient(d, t, axis=0) if rates else d
    dt = float(np.median(np.diff(t)))
    return RideMap(x_units + speed * t[0], est, dt, speed, smoothing=pv.vehicle_smoothing,
                   slow_mean=pv.vehicle_rate_mean, rates=rates,
                   misalignment=pv.map_misalignment)


def _map_ride_problem(ds: xr.Dataset, params: ParameterSet, x_units: np.ndarray) -> str:
    """Why the results ``ds`` cannot be this vehicle's ride map ('' when it can)."""
    import tomllib

    a = ds.attrs
    if a.get("scenario") != "multibody" or "unit" not in ds.sizes:
        return f"a results file of the multibody study is needed, this is of {a.get('scenario')!r}"
    if ds.sizes["unit"] != x_units.size or not np.allclose(ds["unit_x"].values, x_units,
                                                           atol=1e-6):
        return (f"the ride had {ds.sizes['unit']} units at other places in the vehicle, this one "
                f"has {x_units.size}")
    speed = params.scenario.speed
    if not abs(float(a.get("speed_mps", np.nan)) - speed) <= 1e-4 * speed:
        return f"the ride was at {a.get('speed_mps')} m/s, this one at {speed} m/s"
    if int(a.get("seed", -1)) != params.scenario.seed:
        return f"the ride was on another line (seed {a.get('seed')}, this one {params.scenario.seed})"
    recorded = tomllib.loads(str(a.get("params_toml", "")))
    theirs, ours = recorded.get("guideway", {}), params.guideway.model_dump(mode="json")
    differ = sorted(k for k in ours if theirs.get(k) != ours[k])
    if differ:
        return f"the ride was on another line ([guideway] {', '.join(differ)} differ)"
    sc = recorded.get("scenario", {})
    noise_seed = sc.get("sensor_seed", sc.get("seed"))
    if a.get("estimation_method") != "perfect" and noise_seed == params.scenario.noise_seed:
        return (f"the ride drew the same sensor noise as this one (noise seed {noise_seed}), so "
                "its estimation errors would foretell this ride's; an earlier ride's noise is its "
                "own: give one of the two another scenario.sensor_seed")
    if ds.sizes.get("time", 0) < 2:
        return "the ride has fewer than two samples"
    return ""


def preview_source(params: ParameterSet, node_times, *, profile: GuidewayProfile | None,  # noqa: ANN001
                   flexible: bool = False, n_units: int = 1, extent: float = 0.0,
                   body_shapes=None, ride_map=None):  # noqa: ANN001, ANN201
    """The guideway preview of ``params.controller.preview`` for units on the grid ``node_times``.

    Parameters
    ----------
    params : ParameterSet
        ``controller.preview``, the ``[preview]`` map error and span correction,
        ``scenario.speed``, ``guideway.span``.
    node_times : numpy.ndarray, shape (N + 1,), or None
        The controllers' shooting-node times [s] (None: they differ, no preview possible).
    profile : GuidewayProfile or None
        The rigid profile the plant rides (what a map stores); None: none.
    flexible : bool
        The plant rides flexible girders (they deflect under the vehicle: no map of them exists).
    n_units : int
        Control units in a row (a vehicle preview needs units ahead).
    extent : float
        Vehicle length, front to rear magnet [m] (the vehicle preview's store covers it and the
        horizon's reach).
    body_shapes : numpy.ndarray, shape (n_units, n_shapes), optional
        The car bodies' rigid-body shapes at the units (``vehicle.multibody.layout.body_shapes``);
        the vehicle preview passes the local part of the guideway with them when ``[preview]
        vehicle_body = "shared"``.
    ride_map : guideway.preview.RideMap, optional
        The front units' map (``ride_map``), for the vehicle preview.

    Returns
    -------
    VehiclePreview, MapPreview or None
        None for ``none``.
    """
    from maglev.guideway.preview import (
        MapPreview,
        ProfileStore,
        VehiclePreview,
        guideway_map,
    )

    check_preview(params, flexible=flexible, n_units=n_units)
    source = params.controller.preview
    if source == "none":
        return None
    if source == "vehicle" and params.preview.vehicle_body == "shared" and body_shapes is None:
        raise ValueError("[preview] vehicle_body = 'shared' needs the car bodies' shapes")
    if node_times is None:
        raise ValueError(f"controller.preview = {source!r} needs every unit on the same grid")
    speed = params.scenario.speed
    if source == "vehicle":
        reach = speed * float(node_times[-1])
        correct = flexible and params.preview.vehicle_span_correction
        pv = params.preview
        return VehiclePreview(node_times, speed, ProfileStore(capacity=extent + reach + 50.0),
                              span=params.guideway.span if correct else None,
                              one_source=pv.vehicle_one_source, smoothing=pv.vehicle_smoothing,
                              reports=pv.vehicle_reports, rate_mean=pv.vehicle_rate_mean,
                              body_shapes=body_shapes if pv.vehicle_body == "shared" else None,
                              felt_mean=pv.vehicle_felt_mean if pv.vehicle_body == "shared"
                              and pv.vehicle_gap_reference == "local" else 0,
                              learn=pv.vehicle_learn, fit_entry=pv.vehicle_fit_entry,
                              ride_map=ride_map, map_units=pv.vehicle_map_units,
                              map_exit=pv.vehicle_map_exit)
    gmap = guideway_map(profile or GuidewayProfile(None, None), params.preview)
    return MapPreview(gmap, node_times, speed)


def _log_run_end(result: RunResult) -> None:
    """One record when a run ends: how, and its solver failures and baseline samples."""
    a, o = result.dataset.attrs, result.outcome
    failures, fallback = int(a.get("solver_failures", 0)), int(a.get("fallback_steps", 0))
    level = logging.INFO if o.complete and not failures else logging.WARNING
    log.log(level, "%s %s: %s after %d samples (wall %.1f s); %d solver failures, baseline on %d "
            "samples", result.study.name, result.controller, o.message, o.samples, o.wall_s,
            failures, fallback)


def study_attrs(study: Study, controller: str, params: ParameterSet, plant_dt: float,
                outcome: LoopOutcome) -> dict:
    """Results attributes every study writes (the ride, the parameter set, how the run ended)."""
    s = params.scenario
    return {
        "scenario": study.name, "scenario_description": study.description,
        "controller": controller, "weights": study.weights_for(controller), "speed_mps": s.speed,
        "s_nom_m": params.vehicle.s_nom, "f0_hz": params.vehicle.f0,
        "girder_span_m": params.guideway.span, "duration_s": s.duration, "seed": s.seed,
        "plant_dt_s": plant_dt, "params_toml": params_to_toml(params), "wall_s": outcome.wall_s,
        "stop_reason": outcome.message, "stop_status": outcome.status.name,
        "preview": params.controller.preview, "estimation_method": params.estimation.method,
        **provenance_attrs(),
        **({} if params.controller.preview == "none" else
           {"run_label": f"{controller} + {params.controller.preview} preview"}),
    }


def _run_two_mass(study: Study, controller, params: ParameterSet,  # noqa: ANN001
                  progress: Progress | None, observer: Observer | None,
                  plant_sensors: SensorsParams | None = None) -> RunResult:
    from maglev.control import build_controller
    from maglev.control.nmpc.describe import controller_config
    from maglev.sim.two_mass.loop import LoopOptions, run_closed_loop
    from maglev.sim.two_mass.plant import TwoMassPlant

    check_preview(params, flexible=False, n_units=1)
    if isinstance(controller, str):
        controller = build_controller(controller, params, weights=study.weights_for(controller))
    sc = params.scenario
    # the plant carries the scenario's payload (load_factor), the controller the nominal one
    plant = TwoMassPlant(plant_parameters(params).vehicle, plant_magnet(params),
                         params.controller.delta, plant_substeps(params))
    options = LoopOptions(duration=sc.duration, speed=sc.speed, s_nom=params.vehicle.s_nom,
                          I_nom=controller.spec.model.I_nom,
                          computation_delay=sc.computation_delay, seed=sc.noise_seed,
                          guideway_rate_known=study.guideway_rate_known,
                          sensors=params.sensors if plant_sensors is None else plant_sensors)
    profile = guideway_profile(params)
    preview = preview_source(params, controller.spec.node_times(), profile=profile)
    rec, outcome = run_closed_loop(plant, controller, profile, options, progress=progress,
                                   observer=observer, throw=False, preview=preview)
    attrs = study_attrs(study, controller.name, params, plant.h, outcome)
    attrs.update({
        "controller_config": json.dumps(controller_config(controller, study.weights_for(controller.name))),
        "solver_failures": int((rec.data["solver_status"][:rec.n] != 0).sum()),
        "fallback_steps": int(rec.data["fallback"][:rec.n].astype(bool).sum()),
        "compile_s": getattr(controller, "compile_seconds", 0.0),
        "nees_labels": ",".join(getattr(getattr(controller, "estimator", None), "nees_labels", ())),
    })
    ds = rec.to_dataset(complete=outcome.complete, attrs=attrs)
    return RunResult(study, controller.name, outcome, ds, None)


def irregularity_profile(params: ParameterSet) -> GuidewayProfile:
    """The stochastic irregularity of the parameter set alone (no rigid girder bending)."""
    return GuidewayProfile(None, guideway_profile(params).irregularity)


def build_multibody_plant(params: ParameterSet, study: str | Study):  # noqa: ANN201
    """The multibody plant of ``study`` (flexible girders, optional irregularity, RK4 at plant_dt),
    its car bodies carrying ``scenario.load_factor`` times the nominal payload (``plant_parameters``;
    the controllers are built from ``params`` itself)."""
    from maglev.sim.multibody.plant import MultibodyPlant
    from maglev.vehicle.multibody.model import multibody_vehicle

    study = get_study(study)
    profile = irregularity_profile(params) if study.irregularity else None
    loaded = plant_parameters(params)  # scenario.load_factor: car bodies and secondary suspension
    return MultibodyPlant(multibody_vehicle(loaded), plant_magnet(params), loaded,
                          plant_substeps(params), flexible=study.flexible, profile=profile)


def _run_multibody(study: Study, name: str, params: ParameterSet, progress: Progress | None,
                   on_ready: Callable[[float], None] | None, n_workers: int,
                   plant_sensors: SensorsParams | None = None) -> RunResult:
    from maglev.sim.multibody.control import controller_bank
    from maglev.sim.multibody.loop import run_multibody_loop
    from maglev.sim.sensors import Sensors
    from maglev.vehicle.multibody.layout import body_shapes

    plant = build_multibody_plant(params, study)
    check_preview(params, flexible=plant.flexible, n_units=plant.n_units)
    front_map = ride_map(params, plant.vehicle.layout.x_magnet)  # read before the build
    bank = controller_bank(params, [name] * plant.n_units, study.weights, n_workers=n_workers)
    try:
        if on_ready is not None:
            on_ready(bank.build_seconds)
        layout = plant.vehicle.layout
        x_mag = layout.x_magnet
        preview = preview_source(params, bank.node_times, profile=plant.profile,
                                 flexible=plant.flexible, n_units=plant.n_units,
                                 extent=float(x_mag.max() - x_mag.min()),
                                 body_shapes=body_shapes(layout, params.multibody.coupling),
                                 ride_map=front_map)
        sensors = (None if plant_sensors is None else  # None: the loop's, from the parameters
                   Sensors(plant_sensors, plant.delta, plant.n_units, params.scenario.noise_seed))
        rec, outcome, timing = run_multibody_loop(plant, bank, params.scenario.duration,
                                                  progress=progress, throw=False, preview=preview,
                                                  sensors=sensors)
        configs = bank.configs(study.weights)
    finally:
        bank.close()
    failures = rec.unit["solver_status"][:rec.n] != 0
    attrs = study_attrs(study, name, params, plant.h, outcome)
    attrs.update({
        "controller_config": json.dumps(configs[0]),
        "units_share_config": int(all(c == configs[0] for c in configs)),
        "n_units": plant.n_units, "n_dof": plant.n_dof, "flexible_girders": int(study.flexible),
        "irregularity": int(study.irregularity), "n_workers": n_workers,
        "solver_failures": int(failures.sum()),
        "solver_failures_per_unit": json.dumps(failures.sum(axis=0).tolist()),
        "fallback_steps": int(rec.unit["fallback"][:rec.n].astype(bool).sum()),
        "compile_s": bank.compile_seconds, "controllers_build_s": bank.build_seconds,
        "timing": json.dumps(timing.as_dict(rec.n)),
    })
    lay = plant.vehicle.layout
    ds = rec.to_dataset(complete=outcome.complete, attrs=attrs, unit_x=lay.x_magnet,
                        unit_section=lay.section_of_magnet)
    return RunResult(study, name, outcome, ds, None)
