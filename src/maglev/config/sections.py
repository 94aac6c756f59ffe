"""Typed, validated parameter sections (pydantic v2, frozen, no NaN/inf, no unknown keys).

Validation is strict about types: a number field takes a number (an integer where the field is
one), never a boolean or a string (``m1 = true`` or ``m1 = "800"`` is rejected, not read as
1 kg or 800 kg). Every field documents its SI unit in brackets at the end of its description;
the loader checks unit tags against it. Ranges are physical plausibility bounds, not design limits:
they exist so that a typo (a gap of 10 instead of 0.010 m) fails at load time.
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

_STRICT = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, validate_default=True,
                     strict=True)


class Section(BaseModel):
    """Base of all parameter sections: frozen, strict about unknown keys and NaN/inf."""

    model_config = _STRICT


class VehicleParams(Section):
    """Mechanics of one control unit (two-mass model, paper eq. 1) and of the whole vehicle."""

    s_nom: float = Field(0.010, gt=0.0, le=0.05, description="nominal air gap [m]")
    m1: float = Field(800.0, gt=0.0, le=1e5, description="half magnet + 1/4 levitation chassis [kg]")
    m2: float = Field(3100.0, gt=0.0, le=1e6, description="car-body share carried by one unit [kg]")
    f0: float = Field(1.0, gt=0.0, le=50.0, description="suspension eigenfrequency, magnet clamped [Hz]")
    zeta: float = Field(0.2, ge=0.0, lt=2.0, description="suspension damping ratio [-]")
    g: float = Field(9.81, gt=0.0, le=20.0, description="gravitational acceleration [m/s^2]")
    n_sections: int = Field(3, ge=1, le=10, description="vehicle sections [-]")
    units_per_section: int = Field(16, ge=1, le=64, description="half-magnet control units per section [-]")
    empty_mass: float = Field(170e3, gt=0.0, le=1e7, description="empty vehicle, all sections [kg]")

    @property
    def c_k(self) -> float:
        """Suspension stiffness [N/m]: m2 (2 pi f0)^2, so the body on a clamped magnet rings at f0."""
        return self.m2 * (2.0 * math.pi * self.f0) ** 2

    @property
    def c_d(self) -> float:
        """Suspension damping [N s/m]: 2 zeta m2 (2 pi f0)."""
        return 2.0 * self.zeta * self.m2 * 2.0 * math.pi * self.f0

    @property
    def load(self) -> float:
        """Static load the magnet carries at equilibrium, (m1 + m2) g [N]."""
        return (self.m1 + self.m2) * self.g


class MagnetParams(Section):
    """One half-magnet: geometry, winding, iron, eddy currents, and which model to use.

    ``kind`` selects the magnet model used by both control and plant models: ``circuit`` (the
    equivalent magnetic circuit and its tables), ``ideal`` (F = k I^2 / s^2, no saturation), or
    ``table`` (a user's table file, ``table_file``).
    """

    kind: Literal["circuit", "ideal", "table"] = "circuit"
    table_file: str | None = Field(None, description="user table (CSV or npz) when kind = 'table'")
    n_poles: int = Field(6, ge=2, le=24, description="poles of one half-magnet [-]")
    pole_pitch: float = Field(0.258, gt=0.0, le=2.0, description="pole pitch along the track [m]")
    pole_area: float = Field(0.025, gt=0.0, le=1.0, description="face area of one pole [m^2]")
    turns: float = Field(510.0, gt=0.0, le=1e5, description="winding turns per pole pair [-]")
    resistance: float = Field(6.2, gt=0.0, le=1e3, description="coil resistance of the half-magnet [Ohm]")
    tau_eddy: float = Field(0.005, ge=0.0, le=1.0, description="eddy-current time constant [s]")
    pole_width: float = Field(0.12, gt=0.0, le=2.0,
                              description="pole face width along the track [m] (depth = area / width)")
    fringe_coeff: float = Field(0.5, ge=0.0, le=5.0,
                                description="gap fringing: A_eff = (w + c s)(d + c s), c [-]")
    core_length: float = Field(0.45, gt=0.0, le=10.0,
                               description="magnet iron path of one pole pair (2 poles + yoke) [m]")
    core_area: float = Field(0.025, gt=0.0, le=1.0,
                             description="effective magnet-core cross-section of a pole-pair cell [m^2]")
    stator_length: float = Field(0.258, gt=0.0, le=10.0,
                                 description="stator-pack iron path of one pole pair [m]")
    stator_area: float = Field(0.024, gt=0.0, le=1.0,
                               description="effective stator-pack cross-section of a pole-pair cell [m^2]")
    leakage_permeance: float = Field(2.5e-7, ge=0.0, le=1e-4,
                                     description="leakage permeance between the pole shoes of a pair [H]")
    coil_leakage_inductance: float = Field(0.1, ge=0.0, le=100.0,
                                           description="end-winding leakage inductance in air [H]")
    iron_Js: float = Field(1.83, gt=0.1, le=3.0,
                           description="saturation polarisation of the iron (Froehlich B-H) [T]")
    iron_Ha: float = Field(219.0, gt=0.0, le=1e5,
                           description="knee field strength of the iron (Froehlich B-H) [A/m]")
    table_s_min: float = Field(0.002, gt=0.0, le=0.05, description="smallest gap of the tables [m]")
    table_s_max: float = Field(0.025, gt=0.0, le=0.1, description="largest gap of the tables [m]")
    table_current_factor: float = Field(3.0, gt=1.0, le=20.0,
                                        description="tables span I in [0, factor * I_nom] [-]")
    table_n_s: int = Field(240, ge=8, le=2000, description="gap grid points of the tables [-]")
    table_n_I: int = Field(201, ge=8, le=2000, description="current grid points of the tables [-]")

    @model_validator(mode="after")
    def _table_needs_file(self) -> MagnetParams:
        if self.kind == "table" and not self.table_file:
            raise ValueError("kind = 'table' needs table_file (path to a CSV or npz table)")
        if self.table_s_min >= self.table_s_max:
            raise ValueError("table_s_min must be < table_s_max")
        return self


class GuidewayParams(Section):
    """Rigid profile (girder bending + stochastic irregularity) and flexible girders."""

    span: float = Field(24.768, gt=0.0, le=200.0, description="girder span, simply supported [m]")
    bending_amplitude: float = Field(1.0e-3, ge=0.0, le=0.05, description="mid-span sag [m]")
    irregularity: Literal["none", "low", "high"] = Field(
        "low", description="German high-speed vertical PSD class of the stochastic irregularity")
    irregularity_scale: float = Field(
        0.3, ge=0.0, le=10.0, description="amplitude factor on the railway PSD for a maglev guideway [-]")
    wavelength_min: float = Field(1.0, gt=0.0, le=1e3, description="shortest irregularity wavelength [m]")
    wavelength_max: float = Field(120.0, gt=0.0, le=1e4, description="longest irregularity wavelength [m]")
    n_components: int = Field(2000, ge=10, le=200000, description="cosines in the random profile [-]")
    mass_per_length: float = Field(7400.0, gt=0.0, le=1e6, description="girder mass per length [kg/m]")
    f1_girder: float = Field(10.35, gt=0.0, le=1e3, description="first bending eigenfrequency [Hz]")
    damping_girder: float = Field(0.0255, ge=0.0, lt=1.0, description="modal damping ratio [-]")
    n_modes: int = Field(3, ge=1, le=50, description="girder modes kept [-]")

    @model_validator(mode="after")
    def _wavelengths_ordered(self) -> GuidewayParams:
        if self.wavelength_min >= self.wavelength_max:
            raise ValueError("wavelength_min must be < wavelength_max")
        return self


class WeightSet(Section):
    """Diagonal output weight Q on y = [s, dz2, z1ddot, z2ddot, I] and input weight R on u.

    The weights apply to the scaled outputs described in ``maglev.control.scaling``.
    """

    Q: tuple[float, float, float, float, float] = Field(description="diag(Q) [-], scaled outputs")
    R: float = Field(1.0, gt=0.0, description="input weight [-], scaled input")

    @field_validator("Q", mode="before")
    @classmethod
    def _array_as_tuple(cls, value: object) -> object:
        # TOML arrays arrive as lists; strict validation takes only a tuple for a tuple field
        return tuple(value) if isinstance(value, list) else value

    @model_validator(mode="after")
    def _q_nonnegative(self) -> WeightSet:
        if any(q < 0 for q in self.Q):
            raise ValueError("every entry of Q must be >= 0")
        return self


def _default_weights() -> dict[str, WeightSet]:
    return {
        "two-mass-study": WeightSet(Q=(1e2, 1.0, 1.0, 1.0, 1e5), R=1.0),
        # C1M in the two-mass study (the paper states no weights for it): q1 ten times C2M's; with
        # q1 = 1e2 and an accurate electrical model the single-mass controller trades the gap for
        # the current and loses levitation within 1-3 s (docs/electrical_model.md)
        "two-mass-study-C1M": WeightSet(Q=(1e3, 1.0, 1.0, 1.0, 1e5), R=1.0),
        "multibody-study": WeightSet(Q=(1e3, 1e4, 1.0, 1.0, 1e2), R=1.0),
    }


WEIGHT_PRESETS = tuple(_default_weights())
"""The weight presets the scenarios use; ``[controller.weights]`` may redefine them, no others."""


class ControllerParams(Section):
    """NMPC settings shared by all presets (the horizon and model come from the preset)."""

    delta: float = Field(1e-3, gt=0.0, le=0.1, description="sampling period [s]")
    U_min: float = Field(-440.0, ge=-1e4, le=1e4, description="lowest coil voltage [V]")
    U_max: float = Field(440.0, ge=-1e4, le=1e4, description="highest coil voltage [V]")
    nlp_tol: float = Field(1e-6, gt=0.0, le=1.0, description="SQP stopping tolerance [-]")
    max_sqp_iter: int = Field(50, ge=1, le=1000, description="SQP iteration limit [-]")
    fallback_after: int = Field(5, ge=1, le=10000,
                                description="consecutive solver failures before the baseline takes over [-]")
    magnet_eval: Literal["circuit", "bspline", "linear", "surrogate", "analytic"] = Field(
        "circuit", description="how the controller model evaluates the magnet")
    electrical: Literal["eddy", "eddy-reduced", "paper"] = Field(
        "eddy", description="electrical states of the control model: coil current and eddy-current "
        "state ('eddy'), the eddy state alone with the coil current algebraic ('eddy-reduced'), or "
        "the paper's one-state form (eq. 3)")
    observer_pole: float = Field(0.3, ge=0.0, lt=1.0, description="per-sample contraction of the "
                                 "eddy-state observer's error [-] (0: deadbeat)")
    preview: Literal["none", "vehicle", "map"] = Field(
        "none", description="guideway over the horizon: held constant (the paper's assumption), "
        "learnt from the units ahead ('vehicle'), or read from a stored map of the line ('map', "
        "with the error of the [preview] section)")
    weights: dict[str, WeightSet] = Field(
        default_factory=_default_weights,
        description=f"weight presets by name, any of {', '.join(WEIGHT_PRESETS)}")

    @field_validator("weights", mode="before")
    @classmethod
    def _weights_known_and_complete(cls, value: object) -> object:
        """Presets left out keep their default; an empty table or an unknown name is an error."""
        if not isinstance(value, dict):
            return value
        if not value:
            raise ValueError("the weights table is empty; leave it out for the default presets or "
                             f"redefine some of {list(WEIGHT_PRESETS)}")
        unknown = sorted(set(value) - set(WEIGHT_PRESETS))
        if unknown:
            raise ValueError(f"unknown weight preset(s) {unknown}; the presets are "
                             f"{list(WEIGHT_PRESETS)} (pass (Q, R) to build_controller for others)")
        return {**_default_weights(), **value}

    @model_validator(mode="after")
    def _bounds_ordered(self) -> ControllerParams:
        if self.U_min >= self.U_max:
            raise ValueError("U_min must be < U_max")
        return self


class PreviewParams(Section):
    """The error of a stored guideway map (``controller.preview = "map"``), and how the vehicle
    preview works (``controller.preview = "vehicle"``).

    The map is the rigid profile of the line as an earlier ride measured it: the true profile
    shifted along the track by ``map_misalignment`` (the vehicle's position against the map's),
    plus ``map_offset`` and a white noise of ``map_noise_std`` sampled every
    ``map_noise_spacing`` and interpolated linearly (``maglev.guideway.preview.GuidewayMap``).
    """

    map_offset: float = Field(0.0, ge=-0.05, le=0.05, description="constant map error [m]")
    map_noise_std: float = Field(2e-5, ge=0.0, le=0.01,
                                 description="map noise, standard deviation per sample [m]")
    map_noise_spacing: float = Field(0.25, gt=0.0, le=100.0,
                                     description="track distance between map noise samples [m]")
    map_misalignment: float = Field(0.05, ge=-100.0, le=100.0,
                                    description="vehicle position error against the map, "
                                    "positive: the map is read that far ahead [m]")
    map_seed: int = Field(7, ge=0, le=2**32 - 1, description="seed of the map noise [-]")
    vehicle_span_correction: bool = Field(
        False, description="vehicle preview on flexible girders: correct what the unit ahead "
        "reported by the difference of the two units' own reports one girder span earlier "
        "(``VehiclePreview`` with ``span``)")
    vehicle_one_source: bool = Field(
        True, description="vehicle preview: every unit reads one unit's reports (the nearest "
        "ahead that passed its whole horizon) instead of the most recent report of each track "
        "position (``VehiclePreview`` with ``one_source``)")
    vehicle_smoothing: int = Field(
        20, ge=1, le=1000, description="vehicle preview: every unit reports the mean of its last "
        "this many guideway estimates, at the mean of their positions [samples]")
    vehicle_reports: Literal["rate", "position"] = Field(
        "rate", description="vehicle preview: what each unit reports and the units behind read: "
        "its estimate of the guideway's rate, which their horizons integrate ('rate'), or of the "
        "guideway's position, whose differences become the rates ('position')")
    vehicle_rate_mean: int = Field(
        1000, ge=0, le=100000, description="vehicle preview of rates: each unit reports its rate "
        "estimate less that estimate's running mean (two exponential means in a row, each over "
        "this many samples; 0: none) [samples]")
    vehicle_body: Literal["own", "shared"] = Field(
        "shared", description="vehicle preview: each unit's controller model carries its own share "
        "of the car body, which feels every guideway increment ahead the magnet follows ('own', "
        "the paper's two-mass model), or the body the units share, which feels only the "
        "rigid-body fit of all units' increments ('shared': the local rest is passed to the "
        "model, ``SharedBody``)")
    vehicle_gap_reference: Literal["guideway", "local"] = Field(
        "local", description="vehicle preview with a shared body: the cost's gap reference "
        "ahead, the nominal gap ('guideway': the magnet is asked to follow all of the guideway "
        "ahead) or the nominal gap plus what the bodies feel of it ('local': the magnet is asked "
        "to follow only the local part, the gap takes up the rest)")
    vehicle_felt_mean: int = Field(
        40, ge=0, le=100000, description="vehicle preview with a shared body and the local gap "
        "reference: the gap also takes up what the bodies feel of the guideway that has already "
        "arrived (the fit of all units' guideway estimates by the body shapes) less its running "
        "mean (two exponential means in a row, each over this many samples; 0: none, the gap "
        "reference starts at the nominal gap every sample) [samples]")
    vehicle_fit_entry: int = Field(
        20, ge=1, le=100000, description="vehicle preview with a shared body: over how many "
        "samples a unit whose horizon has become wholly known enters the bodies' fit, its "
        "weight rising linearly (1: at once) [samples]")
    vehicle_learn: bool = Field(
        True, description="vehicle preview: the units read what the units ahead reported "
        "(true) or nothing (false: every horizon holds the guideway constant, the paper's "
        "assumption, and only the gap offsets of vehicle_felt_mean act: the units coordinated "
        "without a preview)")
    vehicle_map_ride: str = Field(
        "", description="vehicle preview: a results file of an earlier ride of the same vehicle "
        "at the same speed on the same line (``maglev reproduce multibody``), whose filters' "
        "guideway estimates the vehicle_map_units front-most units read as their horizon (a "
        "relative path is taken from the parameter file's folder; empty: none)")
    vehicle_map_units: int = Field(
        10, ge=0, le=10000, description="vehicle preview with vehicle_map_ride: how many of the "
        "front-most units read their horizon from it instead of from the units ahead [-]")
    vehicle_map_exit: int = Field(
        200, ge=1, le=100000, description="vehicle preview with vehicle_map_ride and a shared "
        "body: over how many samples before the map ends the local parts move linearly from "
        "the bodies' fit with its readers to the fit without them (after it the readers read "
        "the units ahead and stay out of the fit) [samples]")
    body_reference: Literal["held", "guideway"] = Field(
        "held", description="with a preview (vehicle or map), the cost's body-position reference: "
        "relative to the guideway at the horizon's start ('held') or at each stage ('guideway': "
        "the body is asked to follow the guideway ahead)")


class ScenarioParams(Section):
    """A closed-loop ride: speed, length, plant integration step, randomness."""

    speed: float = Field(600.0 / 3.6, ge=0.0, le=300.0, description="vehicle speed [m/s]")
    duration: float = Field(30.0, gt=0.0, le=3600.0, description="simulated time [s]")
    plant_dt: float = Field(1e-4, gt=0.0, le=1e-3, description="plant integrator step [s]")
    seed: int = Field(1, ge=0, le=2**32 - 1, description="seed of the stochastic guideway profile "
                      "and (through a separate stream) of the sensor noise [-]")
    sensor_seed: int | None = Field(
        None, ge=0, le=2**32 - 1, description="seed of the sensor noise alone (through the same "
        "separate stream), so that two rides of one line draw different noise; default the "
        "scenario seed [-]")
    computation_delay: bool = Field(False, description="apply each input one sample late")
    load_factor: float = Field(
        1.0, ge=0.3, le=3.0,
        description="the plant's car-body mass m2 times this factor, its suspension stiffness and "
        "damping with it (f0, zeta kept: air springs with level control); the controllers keep "
        "the nominal vehicle [-]")

    @property
    def noise_seed(self) -> int:
        """The seed of the sensor noise: ``sensor_seed``, else ``seed``."""
        return self.seed if self.sensor_seed is None else self.sensor_seed

    @model_validator(mode="before")
    @classmethod
    def _noise_gap_std_moved(cls, data: object) -> object:
        if isinstance(data, dict) and "noise_gap_std" in data:
            raise ValueError("noise_gap_std is no longer a scenario key: the gap sensor's noise is "
                             "[sensors.gap] noise_std (std [m], with the other sensors' noise, bias, "
                             "bandwidth, delay and resolution); move the value there")
        return data


class _SensorParams(Section):
    """What every sensor model has besides its noise, bias and resolution (their units differ).

    A sensor's reading at sample k is ``Q(LP(x)[k - d] + bias + noise[k - d])``: the true signal x
    through a first-order low-pass LP (``bandwidth``), plus the constant ``bias`` and white noise of
    std ``noise_std``, ``delay_samples`` = d samples late, quantised to ``resolution`` (Q);
    ``maglev.sim.sensors``.
    """

    bandwidth: float = Field(0.0, ge=0.0, le=1e5, description="first-order low-pass cut-off; 0: "
                             "no low-pass (a bandwidth far above the sampling rate) [Hz]")
    delay_samples: int = Field(0, ge=0, le=100, description="transport delay in whole samples [-]")

    @property
    def reading_variance(self) -> float:
        """Variance of a reading about its signal: the noise's and the quantisation's
        (``resolution^2 / 12``) [unit^2]."""
        return self.noise_std**2 + self.resolution**2 / 12.0


class GapSensorParams(_SensorParams):
    """Gap sensor on the magnet (inductive, as on the Transrapid), reading the air gap s."""

    noise_std: float = Field(1e-5, ge=0.0, le=1e-3, description="white noise, std [m]")
    bias: float = Field(1e-5, ge=-1e-3, le=1e-3, description="constant offset; nothing observes "
                        "it: the controllers hold the measured gap, the true gap is off by -bias [m]")
    resolution: float = Field(20e-3 / 4096, ge=0.0, le=1e-3,
                              description="quantisation step; 0: none [m]")


class MagnetAccelerometerParams(_SensorParams):
    """Accelerometer on the magnet (levitation chassis), z down, gravity removed: z1''."""

    noise_std: float = Field(0.01458, ge=0.0, le=10.0, description="white noise, std [m/s^2]")
    bias: float = Field(0.01, ge=-1.0, le=1.0, description="constant offset [m/s^2]")
    bandwidth: float = Field(250.0, ge=0.0, le=1e5, description="first-order low-pass cut-off; "
                             "0: no low-pass [Hz]")
    resolution: float = Field(9.80665 / 51200, ge=0.0, le=1.0,
                              description="quantisation step; 0: none [m/s^2]")


class CurrentSensorParams(_SensorParams):
    """Coil-current sensor of the chopper (closed-loop Hall transducer)."""

    noise_std: float = Field(0.02, ge=0.0, le=10.0, description="white noise, std [A]")
    bias: float = Field(0.05, ge=-5.0, le=5.0, description="constant offset [A]")
    resolution: float = Field(140.0 / 4096, ge=0.0, le=1.0,
                              description="quantisation step; 0: none [A]")


class DeflectionSensorParams(_SensorParams):
    """Height sensor of the secondary suspension (air spring): deflection z2 - z1."""

    noise_std: float = Field(5e-5, ge=0.0, le=1e-2, description="white noise, std [m]")
    bias: float = Field(5e-5, ge=-5e-3, le=5e-3, description="constant offset [m]")
    bandwidth: float = Field(100.0, ge=0.0, le=1e5, description="first-order low-pass cut-off; "
                             "0: no low-pass [Hz]")
    resolution: float = Field(100e-3 / 4096, ge=0.0, le=1e-3,
                              description="quantisation step; 0: none [m]")


class BodyAccelerometerParams(_SensorParams):
    """Car-body accelerometer above the unit (a ride-comfort sensor), z down, gravity removed: z2''."""

    noise_std: float = Field(0.004373, ge=0.0, le=10.0, description="white noise, std [m/s^2]")
    bias: float = Field(0.003, ge=-1.0, le=1.0, description="constant offset [m/s^2]")
    bandwidth: float = Field(250.0, ge=0.0, le=1e5, description="first-order low-pass cut-off; "
                             "0: no low-pass [Hz]")
    resolution: float = Field(9.80665 / 256000, ge=0.0, le=1.0,
                              description="quantisation step; 0: none [m/s^2]")


class SensorsParams(Section):
    """What one control unit measures (``maglev.sim.sensors``): one sub-table per sensor.

    The sensed signals, per unit and in this order: gap ``s``, magnet acceleration ``z1ddot``,
    coil current ``I``, suspension deflection ``deflection`` = z2 - z1, car-body acceleration
    ``z2ddot``; absolute SI values. See ``docs/sensors.md`` for the defaults' sources.
    """

    NAMES: ClassVar[tuple[str, ...]] = ("gap", "magnet_accelerometer", "current", "deflection",
                                        "body_accelerometer")
    """The sub-tables in the order of the sensed signals (``SIGNALS``)."""

    SIGNALS: ClassVar[tuple[str, ...]] = ("s", "z1ddot", "I", "deflection", "z2ddot")
    """The sensed signals of one unit, in this order (the sensors' columns, the estimators' input)."""

    KEYS: ClassVar[tuple[str, ...]] = tuple(f"meas_{name}" for name in SIGNALS)
    """Names of the sensed values in the loops' measurement mappings (``meas_s``, ...)."""

    gap: GapSensorParams = GapSensorParams()
    magnet_accelerometer: MagnetAccelerometerParams = MagnetAccelerometerParams()
    current: CurrentSensorParams = CurrentSensorParams()
    deflection: DeflectionSensorParams = DeflectionSensorParams()
    body_accelerometer: BodyAccelerometerParams = BodyAccelerometerParams()

    def by_signal(self) -> tuple[_SensorParams, ...]:
        """The five sensors in the order of the sensed signals (``NAMES``)."""
        return tuple(getattr(self, name) for name in self.NAMES)


class MultibodyParams(Section):
    """The detailed (multibody) vehicle: the values the two-mass model does not hold.

    Masses and the secondary suspension follow from ``VehicleParams`` (m1, m2, f0, zeta); see
    ``maglev.vehicle.multibody`` and ``docs/multibody.md`` for the derivation.
    """

    section_length: float = Field(25.0, gt=1.0, le=100.0,
                                  description="car-body length, joint to joint [m]")
    magnet_fraction: float = Field(0.6, gt=0.0, lt=1.0,
                                   description="half-magnet share of m1 (rest: 1/4 chassis) [-]")
    primary_frequency: float = Field(50.0, gt=1.0, le=500.0,
                                     description="half magnet on its clamped chassis [Hz]")
    primary_damping: float = Field(0.05, ge=0.0, lt=1.0,
                                   description="damping ratio of that primary mode [-]")
    secondary_offset: float = Field(1.548, ge=0.0, le=20.0,
                                    description="secondary springs at +- this from chassis centre [m]")
    body_gyration_radius: float = Field(7.2, gt=0.0, le=50.0,
                                        description="car-body pitch radius of gyration [m]")
    chassis_gyration_radius: float = Field(1.8, gt=0.0, le=20.0,
                                           description="levitation-chassis pitch radius of gyration [m]")
    coupling: Literal["joint", "spring"] = Field(
        "joint", description="car bodies joined by a hinge (constraint) or a stiff spring-damper")
    coupling_stiffness: float = Field(1.0e9, gt=0.0, le=1e12,
                                      description="vertical coupling spring (coupling = 'spring') [N/m]")
    coupling_damping: float = Field(5.0e5, ge=0.0, le=1e10,
                                    description="vertical coupling damper (coupling = 'spring') [N s/m]")
    girder_load: Literal["distributed", "point"] = Field(
        "distributed", description="magnet force on the girder: over the magnet length, or a point")

    @model_validator(mode="after")
    def _offset_inside_chassis(self) -> MultibodyParams:
        if self.secondary_offset >= self.section_length / 2:
            raise ValueError("secondary_offset must be < section_length / 2")
        return self


class EstimationParams(Section):
    """How a control unit turns its sensors into its controller's state (``maglev.control.estimation``).

    ``method = "ekf"``: an extended Kalman filter on the controller's model, augmented with the
    guideway at the magnet, an unknown force on the magnet and the accelerometer biases; its
    measurement noise follows from ``[sensors]``, its process noise is set here (continuous-time
    spectral densities). ``method = "perfect"``: the paper's full state measurement (the true
    states go to the controller, the sensors are not used; the eddy-current state, which no
    sensor of a real unit measures, is still reconstructed by its observer).
    """

    method: Literal["ekf", "perfect"] = Field("ekf", description="state estimation method")
    offset_free: bool = Field(True, description="use the estimated disturbance force: the model "
                              "carries it and the cost references move to its steady state")
    guideway_rate_in_horizon: bool = Field(
        False, description="hand the estimated guideway rate to the controller, held over the "
        "horizon (False: the paper's d_gw_dot = 0)")
    guideway_accel_psd: float = Field(
        0.5, gt=0.0, le=1e6, description="white noise driving the guideway rate, spectral density "
        "[m^2/s^3]")
    guideway_frequency: float = Field(5.0, gt=0.0, le=1e3, description="centre frequency of the "
                                      "guideway model, a driven damped oscillator [Hz]")
    guideway_damping: float = Field(0.7, gt=0.0, le=10.0,
                                    description="damping ratio of the guideway model [-]")
    force_psd: float = Field(1e3, gt=0.0, le=1e12, description="random walk of the disturbance "
                             "force, two-mass models, spectral density [N^2/s]")
    force_psd_single_mass: float = Field(
        1e6, gt=0.0, le=1e14, description="the same for a single-mass model, whose disturbance "
        "also carries the suspension's dynamic force [N^2/s]")
    bias_psd: float = Field(1e-6, gt=0.0, le=1e2, description="random walk of the accelerometer "
                            "biases, spectral density [m^2/s^5]")
    deflection_bias_psd: float = Field(
        1e-10, gt=0.0, le=1.0, description="random walk of the deflection sensor's bias (and of slow "
        "level-control motion), spectral density [m^2/s]")
    acceleration_model_std: float = Field(
        0.3, ge=0.0, le=100.0, description="the control model's error on the magnet's "
        "acceleration the magnet accelerometer reads (vibration modes it does not have), added "
        "to its noise [m/s^2]")
    body_acceleration_model_std: float = Field(
        0.03, ge=0.0, le=100.0, description="the same for the car body's acceleration the body "
        "accelerometer reads (the unit's model carries its own share of the body; the detailed "
        "vehicle's bodies are shared) [m/s^2]")
    gap_integral_time: float = Field(
        10.0, ge=0.0, le=1e3, description="integral action on the estimated gap error for the "
        "offset-free targets, time constant [s] (0: none; the disturbance force alone)")
    gap_offset_std: float = Field(
        1e-5, ge=0.0, le=1e-3, description="the gap sensor's offset as the filter's designer knows "
        "it, std for the consider covariance (not estimated: nothing observes it) [m]")
    current_offset_std: float = Field(
        0.05, ge=0.0, le=10.0, description="the current sensor's offset as the filter's designer "
        "knows it, std for the consider covariance (not estimated) [A]")
    magnet_motion: Literal["model", "accelerometer"] = Field(
        "accelerometer", description="how each unit's filter predicts the magnet's motion: by the "
        "control model's force balance (the magnet accelerometer only a measurement of it), or "
        "with the magnet accelerometer's reading as the prediction's input as well "
        "(``maglev.control.estimation``, 'Accelerometers as inputs')")
    body_motion: Literal["model", "accelerometer"] = Field(
        "accelerometer", description="the same for the car body above the unit: by its own air "
        "spring in the two-mass model, or with the body accelerometer's reading as input as "
        "well (whatever moves the body, the other units included); no effect for a single-mass "
        "model")
    velocity_psd: float = Field(1e-4, ge=0.0, le=1e3, description="model error on the magnet's "
                                "and the body's velocity, spectral density [m^2/s^3] (where "
                                "the model predicts them; an accelerometer read as an input "
                                "puts its own noise there instead)")
    current_psd: float = Field(1e-2, ge=0.0, le=1e6, description="model error on each electrical "
                               "state, spectral density [A^2/s]")
