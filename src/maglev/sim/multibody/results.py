"""Recording a multibody run: dims ``time`` x ``unit`` (48, front to rear) and ``time`` x
``section`` (front, middle, rear).

Per unit: ``gap``, ``gap_error``, ``z1ddot``, ``dz2``, ``current``, ``voltage``, ``d_gw``,
``solve_time``, ``wall_time``, ``solver_status``, ``sqp_iter``, ``fallback``, and the unit's
estimates ``est_gap_error``, ``est_d_gw``, ``est_d_gw_dot``, ``est_F_d``, ``nees`` (NaN with full state
measurement). Per section:
``z2ddot`` (car-body acceleration at the section centre, the study's comfort signal) and ``z2``.
Coordinates: ``unit_x`` (offset of the magnet centre in the vehicle [m]), ``unit_section``.
Attributes as in the two-mass files (``maglev.sim.results``).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

SECTIONS = ("front", "middle", "rear")

UNIT_VARIABLES: dict[str, tuple[str, str, type]] = {
    "gap": ("m", "air gap s", np.float64),
    "gap_error": ("m", "air gap error s - s_nom", np.float64),
    "z1ddot": ("m/s^2", "magnet vertical acceleration, down positive", np.float32),
    "dz2": ("m", "car-body position above the magnet relative to the guideway (as measured)",
            np.float32),
    "current": ("A", "coil current I", np.float32),
    "voltage": ("V", "coil voltage U applied over the sample", np.float32),
    "d_gw": ("m", "guideway position at the magnet (girder deflection + rigid profile)", np.float32),
    "solve_time": ("s", "solver time per sample (acados time_tot)", np.float32),
    "wall_time": ("s", "wall time of the controller's Python call per sample", np.float32),
    "solver_status": ("1", "solver status (0 = success)", np.int8),
    "sqp_iter": ("1", "SQP iterations", np.int16),
    "fallback": ("1", "1 when the fallback (baseline) controller produced the input", np.int8),
    "est_gap_error": ("m", "estimated air gap error (NaN: full state measurement)", np.float32),
    "est_d_gw": ("m", "estimated guideway position at the magnet", np.float32),
    "est_d_gw_dot": ("m/s", "estimated guideway rate at the magnet", np.float32),
    "est_F_d": ("N", "estimated disturbance force on the magnet, down positive", np.float32),
    "nees": ("1", "normalised estimation error squared of the unit's filter", np.float32),
}
SECTION_VARIABLES: dict[str, tuple[str, str, type]] = {
    "z2ddot": ("m/s^2", "car-body vertical acceleration at the section centre, down positive",
               np.float64),
    "z2": ("m", "car-body vertical position at the section centre (absolute)", np.float64),
}


class MultibodyRecorder:
    """Preallocated per-sample storage.

    Parameters
    ----------
    n_samples : int
    delta : float
        Sample period [s].
    n_units, n_sections : int
    """

    def __init__(self, n_samples: int, delta: float, n_units: int, n_sections: int = 3) -> None:
        self.delta = delta
        self.n = 0
        self.n_units, self.n_sections = n_units, n_sections

        def alloc(kind: type, width: int) -> np.ndarray:
            fill = np.nan if np.issubdtype(kind, np.floating) else 0
            return np.full((n_samples, width), fill, dtype=kind)

        self.unit = {k: alloc(v[2], n_units) for k, v in UNIT_VARIABLES.items()}
        self.section = {k: alloc(v[2], n_sections) for k, v in SECTION_VARIABLES.items()}

    def append(self, **values: np.ndarray) -> None:
        """Store one sample (per-unit arrays (n_units,), per-section arrays (n_sections,))."""
        k = self.n
        for name, value in values.items():
            (self.unit if name in self.unit else self.section)[name][k] = value
        self.n += 1

    def to_dataset(self, *, complete: bool, attrs: dict, unit_x: np.ndarray,
                   unit_section: np.ndarray, compress: bool = True) -> xr.Dataset:
        """The recorded samples as a Dataset (only the samples taken)."""
        n = self.n
        data = {}
        for name, (unit, long, _) in UNIT_VARIABLES.items():
            data[name] = (("time", "unit"), self.unit[name][:n], {"units": unit, "long_name": long})
        for name, (unit, long, _) in SECTION_VARIABLES.items():
            data[name] = (("time", "section"), self.section[name][:n],
                          {"units": unit, "long_name": long})
        ds = xr.Dataset(data, coords={
            "time": ("time", np.arange(n) * self.delta, {"units": "s"}),
            "unit": ("unit", np.arange(self.n_units)),
            "section": ("section", list(SECTIONS[:self.n_sections])),
            "unit_x": ("unit", np.asarray(unit_x, float), {"units": "m",
                                                            "long_name": "magnet offset in vehicle"}),
            "unit_section": ("unit", np.asarray(unit_section, np.int8)),
        })
        if compress:
            for name in (*UNIT_VARIABLES, *SECTION_VARIABLES):
                ds[name].encoding.update({"zlib": True, "complevel": 4})
        ds.attrs.update(attrs)
        ds.attrs["complete"] = int(bool(complete))
        ds.attrs["n_samples"] = int(n)
        return ds
