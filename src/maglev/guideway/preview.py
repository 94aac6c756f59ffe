"""Guideway preview: the guideway a unit will meet over its horizon, one value per shooting node.

The paper's controller holds the guideway constant over the horizon (d_gw_dot = 0). On a vehicle
with many units in a row the units ahead have already passed what a unit will meet, and a stored
map of the line holds it too. This module turns either source into the stage-wise guideway
parameters of one unit's OCP:

* ``stage_parameters``: guideway positions at the shooting nodes -> per stage
  ``[d_gw_k, d_gw_dot_k]``, the rate being the mean rate over interval k,
  ``(d_{k+1} - d_k) / (tau_{k+1} - tau_k)`` (the OCP holds a stage's parameters over its
  interval, so its RK4 step then moves the gap by exactly the previewed change of the guideway);
* ``ProfileStore``: the guideway (or its rate) as a function of track position, written by the
  units as they pass (each unit's reports joined linearly between consecutive samples) and read
  by the units behind; the most recent report of a position wins (on flexible girders the
  nearest unit ahead saw the girder most recently); a ring buffer over ``capacity`` metres of
  track;
* ``VehiclePreview``: per sample, every unit reads its horizon from the store (``horizon``: what
  the units ahead reported up to the previous sample), then, once its controller has run, reports
  the guideway it estimated at its track position, or its rate (``report``; with rates the
  horizon integrates them, ``integrated_horizon``);
* ``GuidewayMap`` and ``MapPreview``: a stored map of the rigid profile with a stated error
  (``[preview]`` of the parameter file: offset, noise, misalignment in position) and the horizon
  read from it;
* ``RideMap``: what every unit of a vehicle met on an earlier ride of the line, as a function of
  track position: the horizon of the front units, which have no unit ahead (``VehiclePreview``
  with ``ride_map``).

Both previews anchor the horizon at the unit's own estimate ``d_est`` (what the loop or the
estimator gives as d_gw at the magnet): ``d_k = d_est + (g(X + v tau_k) - g(X))`` with g the
stored profile. A constant offset of the stored profile therefore cancels, and only the
increments ahead enter the prediction. What is not known (a track position no unit has passed
yet, as for the front unit or at the start of a ride) falls back to constant: the nodes after the
last known one hold its value, and with nothing known the horizon is the paper's
``d_k = d_est``, rate 0.

Positions are track positions [m] (x forward, as ``GuidewayProfile``); the guideway is z down
[m]; times from the start of the horizon [s].
"""

from __future__ import annotations

import numpy as np

from maglev.config.sections import PreviewParams
from maglev.guideway.profile import GuidewayProfile

__all__ = ["GuidewayMap", "MapPreview", "ProfileStore", "RideMap", "SharedBody", "VehiclePreview",
           "advance", "anchored_horizon", "guideway_map", "integrated_horizon", "stage_parameters"]


def stage_parameters(d_nodes: np.ndarray, node_times: np.ndarray) -> np.ndarray:
    """Stage-wise guideway parameters from the guideway at the shooting nodes.

    Parameters
    ----------
    d_nodes : numpy.ndarray, shape (..., N + 1)
        Guideway position d_gw at the node times [m].
    node_times : numpy.ndarray, shape (N + 1,)
        Shooting-node times from the start of the horizon [s], increasing.

    Returns
    -------
    numpy.ndarray, shape (..., N + 1, 2)
        ``[d_gw_k, d_gw_dot_k]`` [m, m/s]: the position at node k and the mean rate over interval
        k; the last node (no interval) repeats the last rate.
    """
    d = np.asarray(d_nodes, dtype=float)
    tau = np.asarray(node_times, dtype=float)
    if d.shape[-1] != tau.shape[0] or tau.shape[0] < 2:
        raise ValueError(f"d_nodes needs {tau.shape[0]} (>= 2) nodes on its last axis, got {d.shape}")
    out = np.empty(d.shape + (2,))
    out[..., 0] = d
    rate = np.diff(d, axis=-1) / np.diff(tau)
    out[..., :-1, 1] = rate
    out[..., -1, 1] = rate[..., -1]
    return out


def advance(P: np.ndarray, node_times: np.ndarray, dt: float) -> np.ndarray:
    """The stage parameters of the horizon that starts ``dt`` later, predicted from ``P``.

    Parameters
    ----------
    P : numpy.ndarray, shape (N + 1, 2)
        ``[d_gw_k, d_gw_dot_k]`` at ``node_times`` (``stage_parameters``).
    node_times : numpy.ndarray, shape (N + 1,)
        Shooting-node times [s].
    dt : float
        Time the horizon moves on [s] (one sample).

    Returns
    -------
    numpy.ndarray, shape (N + 1, 2)
        The positions interpolated linearly at ``node_times + dt`` (held after the last node) and
        their interval rates: on a uniform grid of step ``dt``, the rows of ``P`` moved up by
        one, the last position held.
    """
    tau = np.asarray(node_times, dtype=float)
    d = np.asarray(P, dtype=float)[:, 0]
    return stage_parameters(np.interp(tau + dt, tau, d), tau)


class SharedBody:
    """The part of every unit's guideway ahead that the car bodies do not feel.

    The bodies ride on all units' suspensions as rigid bodies: if every magnet follows its own
    guideway increment, a body moves with the least-squares fit of those increments by its
    rigid-body shapes (``maglev.vehicle.multibody.layout.body_shapes``), not with each unit's own
    increment. What is left after the fit is each unit's local part.

    Only units whose whole horizon is known enter the fit, and only they get a local part; the
    others keep the paper's model (local part zero). Where a unit's horizon holds the guideway
    because nothing is known (the front units, the first samples of a ride), its zero
    increments would pull the fit toward a flat guideway, and a local part of minus the fit
    would tell it that the body moves under it while its guideway stays, which it would counter
    alone (the front units then shook the front body at the girder-passing frequency). A horizon
    known in part is no better: its known prefix grows and shrinks by a node from sample to
    sample (0.167 m per sample over 0.05 m cells), and the local part's step there made a 330 Hz
    line in that unit's voltage (docs/preview.md).

    Parameters
    ----------
    shapes : numpy.ndarray, shape (n, n_shapes)
        The bodies' rigid-body shapes at the units [-].
    """

    def __init__(self, shapes: np.ndarray) -> None:
        self.shapes = np.asarray(shapes, dtype=float)
        if self.shapes.ndim != 2 or self.shapes.shape[0] < 1:
            raise ValueError(f"shapes need shape (n_units, n_shapes), got {self.shapes.shape}")
        self._fits: dict[bytes, np.ndarray] = {}

    @property
    def n_units(self) -> int:
        """Units the shapes are for."""
        return self.shapes.shape[0]

    def _residual(self, used: np.ndarray) -> np.ndarray:
        """``I - B pinv(B)`` over the ``used`` units (bool (n,)), zero rows and columns for the
        others, shape (n, n); cached (after the first samples of a ride the set stays)."""
        key = used.tobytes()
        if key not in self._fits:
            R = np.zeros((self.n_units, self.n_units))
            if used.any():
                B = self.shapes[used]
                R[np.ix_(used, used)] = np.eye(B.shape[0]) - B @ np.linalg.pinv(B)
            self._fits[key] = R
        return self._fits[key]

    def local(self, d_nodes: np.ndarray, n_known: np.ndarray | None = None,
              weights: np.ndarray | None = None) -> np.ndarray:
        """Each unit's local part of its guideway ahead.

        Parameters
        ----------
        d_nodes : numpy.ndarray, shape (n, N + 1)
            Every unit's guideway at its horizon's nodes [m].
        n_known : numpy.ndarray of int, shape (n,), optional
            How many of each unit's first nodes are known (``VehiclePreview.known_nodes``); only
            units that know all N + 1 count. Default: all do.
        weights : numpy.ndarray, shape (n,), optional
            Each counting unit's weight in [0, 1] (``VehiclePreview``'s entry ramp): its share in
            a weighted least-squares fit, and the factor on its own local part. A unit that has
            just entered the fit, at a small weight, moves neither the fit nor its own
            reference by much. Default: 1 for every unit.

        Returns
        -------
        numpy.ndarray, shape (n, N + 1)
            The increments ``d_k - d_0`` less their fit at each node [m] for the units with a
            whole, finite horizon; zero at node 0 and for the other units (NaN for a non-finite
            horizon).
        """
        d = np.asarray(d_nodes, dtype=float)
        if d.shape[0] != self.n_units:
            raise ValueError(f"the body shapes are for {self.n_units} units, got {d.shape[0]}")
        inc = d - d[:, :1]
        finite = np.all(np.isfinite(inc), axis=1)
        used = finite if n_known is None else finite & (np.asarray(n_known) >= d.shape[1])
        w = None if weights is None else np.clip(np.asarray(weights, dtype=float), 0.0, 1.0)
        if w is not None:
            used = used & (w > 0.0)
        if w is None or np.all(w[used] == 1.0):
            local = self._residual(used) @ np.where(used[:, None], inc, 0.0)
        else:  # fit of sqrt(w) B to sqrt(w) inc over the used units, the residual times w
            local = np.zeros_like(inc)
            r = np.sqrt(w[used])[:, None]
            B = self.shapes[used]
            fit = B @ (np.linalg.pinv(r * B) @ (r * inc[used]))
            local[used] = w[used, None] * (inc[used] - fit)
        local[~finite] = np.nan
        return local

    def felt(self, d_now: np.ndarray) -> np.ndarray:
        """What the bodies feel of the guideway now: its fit by the shapes at every unit.

        Parameters
        ----------
        d_now : numpy.ndarray, shape (n,)
            Every unit's guideway at its magnet now [m] (its estimate).

        Returns
        -------
        numpy.ndarray, shape (n,)
            The least-squares fit of ``d_now`` by the shapes over the units with a finite value,
            at every unit [m]: where the bodies would be if every magnet followed its guideway
            (NaN for a unit without a finite value).
        """
        d = np.asarray(d_now, dtype=float).ravel()
        if d.shape[0] != self.n_units:
            raise ValueError(f"the body shapes are for {self.n_units} units, got {d.shape[0]}")
        finite = np.isfinite(d)
        d0 = np.where(finite, d, 0.0)
        return np.where(finite, d0 - self._residual(finite) @ d0, np.nan)


def _follow_two_means(means: np.ndarray, x: np.ndarray, n: int) -> np.ndarray:
    """Two exponential means in a row, each over ``n`` samples, moved on by ``x`` (k,) where it
    is finite; ``means`` (2, k) is updated in place. Returns the second, ``means[1]``."""
    ok = np.isfinite(x)
    means[0, ok] += (x[ok] - means[0, ok]) / n
    means[1, ok] += (means[0, ok] - means[1, ok]) / n
    return means[1]


def anchored_horizon(d_est: np.ndarray, stored: np.ndarray, known: np.ndarray) -> np.ndarray:
    """The guideway at the nodes: the unit's estimate plus the stored increments ahead.

    Parameters
    ----------
    d_est : numpy.ndarray, shape (n,)
        Each unit's own guideway estimate at its magnet now [m].
    stored : numpy.ndarray, shape (n, N + 1)
        Stored guideway at the node positions [m] (anything where not ``known``).
    known : numpy.ndarray of bool, shape (n, N + 1)
        Where ``stored`` holds a value.

    Returns
    -------
    numpy.ndarray, shape (n, N + 1)
        ``d_est + stored_k - stored_0`` over the known prefix (the nodes up to the first unknown
        one), the last known value held after it; ``d_est`` everywhere when node 0 is unknown.
    """
    d_est = np.asarray(d_est, dtype=float)
    prefix = np.cumprod(np.asarray(known, dtype=bool), axis=1).astype(bool)
    n_known = prefix.sum(axis=1)
    inc = np.where(prefix, stored - np.where(prefix[:, :1], stored[:, :1], 0.0), 0.0)
    last = inc[np.arange(inc.shape[0]), np.maximum(n_known - 1, 0)]
    inc = np.where(prefix, inc, last[:, None])
    return d_est[:, None] + inc


def integrated_horizon(d_est: np.ndarray, rates: np.ndarray, known: np.ndarray,
                       node_times: np.ndarray) -> np.ndarray:
    """The guideway at the nodes from stored rates: the unit's estimate plus their integral.

    Parameters
    ----------
    d_est : numpy.ndarray, shape (n,)
        Each unit's own guideway estimate at its magnet now [m].
    rates : numpy.ndarray, shape (n, N + 1)
        Stored guideway rates d_gw_dot at the node positions [m/s] (anything where not
        ``known``).
    known : numpy.ndarray of bool, shape (n, N + 1)
        Where ``rates`` holds a value.
    node_times : numpy.ndarray, shape (N + 1,)
        Shooting-node times [s].

    Returns
    -------
    numpy.ndarray, shape (n, N + 1)
        ``d_est`` plus the trapezoidal integral of the rates over the known prefix (the nodes up
        to the first unknown one), the last value held after it; ``d_est`` everywhere when node 0
        is unknown. ``stage_parameters`` of it gives back the mean of the two nodes' rates on
        every known interval and zero after.
    """
    d_est = np.asarray(d_est, dtype=float)
    prefix = np.cumprod(np.asarray(known, dtype=bool), axis=1).astype(bool)
    r = np.where(prefix, rates, 0.0)
    both = prefix[:, 1:]  # an interval counts when its end node is known (then its start is too)
    step = np.where(both, 0.5 * (r[:, :-1] + r[:, 1:]) * np.diff(node_times)[None, :], 0.0)
    return d_est[:, None] + np.concatenate([np.zeros((r.shape[0], 1)), np.cumsum(step, axis=1)],
                                           axis=1)


def _centred_mean(a: np.ndarray, n: int) -> np.ndarray:
    """The mean of ``a`` (T, ...) over the 2 (n // 2) + 1 samples centred on each sample (along
    axis 0; the end samples repeated beyond the ends): a low-pass without a lag."""
    from scipy.ndimage import uniform_filter1d

    return uniform_filter1d(a, 2 * (n // 2) + 1, axis=0, mode="nearest") if n > 1 else a


class RideMap:
    """What every unit met on an earlier ride of the line, as a function of track position.

    The front units of a vehicle have no unit ahead: the vehicle preview cannot give them their
    horizon. An earlier ride of the same vehicle at the same speed on the same line can: on
    flexible girders each unit meets the deflection of a girder loaded by the vehicle ahead of
    it, which repeats ride after ride, and the irregularity is the line's. Each unit reads its
    own record (unit i of the earlier ride for unit i now), at the track positions of its
    horizon's nodes.

    The record is smoothed without a lag, as a map made after the ride can be: a centred mean
    over ``smoothing`` samples (the vehicle preview's reports average as many, but lag behind),
    and for rates less a slowly wandering mean (the centred mean over ``slow_mean`` samples
    taken twice, in the role of the store's running mean, ``VehiclePreview`` ``rate_mean``).

    Parameters
    ----------
    x_start : numpy.ndarray, shape (n,)
        Track position of each unit's magnet at the record's first sample [m].
    values : numpy.ndarray, shape (T, n)
        Each unit's record per sample: its estimate of the guideway's rate [m/s] (or, with
        ``rates=False``, of the guideway [m]); a non-finite value is not known.
    dt : float
        Sample period of the record [s].
    speed : float
        Speed of the recorded ride [m/s] (> 0).
    smoothing : int
        Samples of the centred mean (1: none).
    slow_mean : int
        Samples of the slow mean taken off the rates (0: none; ignored for positions).
    rates : bool
        ``values`` are rates (the default) or positions.
    misalignment : float
        The vehicle's position error against the map [m]: it is read this far ahead of the true
        position (``[preview] map_misalignment``).
    """

    def __init__(self, x_start: np.ndarray, values: np.ndarray, dt: float, speed: float, *,
                 smoothing: int = 1, slow_mean: int = 0, rates: bool = True,
                 misalignment: float = 0.0) -> None:
        v = np.asarray(values, dtype=float)
        self.x_start = np.asarray(x_start, dtype=float).ravel()
        if v.ndim != 2 or v.shape[1] != self.x_start.size or v.shape[0] < 2:
            raise ValueError(f"values need shape (T >= 2, {self.x_start.size}), got {v.shape}")
        if not (dt > 0.0 and speed > 0.0):
            raise ValueError(f"dt and speed must be > 0, got {dt!r}, {speed!r}")
        if smoothing < 1 or slow_mean < 0:
            raise ValueError(f"smoothing must be >= 1, slow_mean >= 0, got {smoothing}, {slow_mean}")
        self.known = np.isfinite(v)
        v = np.where(self.known, v, 0.0)
        v = _centred_mean(v, smoothing)
        if rates and slow_mean > 0:
            v = v - _centred_mean(_centred_mean(v, slow_mean), slow_mean)
        self.values = v
        self.step = float(speed) * float(dt)  # track distance per sample [m]
        self.rates = bool(rates)
        self.misalignment = float(misalignment)

    @property
    def n_units(self) -> int:
        """Units recorded."""
        return self.x_start.size

    def remaining(self, units: np.ndarray, X: np.ndarray) -> np.ndarray:
        """Samples of the record left ahead of track positions ``X`` (k,) [m] for ``units``
        (k,): how many samples later a position moving on with the recorded speed leaves the
        record's end (negative once it has)."""
        units = np.asarray(units, dtype=int).ravel()
        end = self.x_start[units] + self.step * (self.values.shape[0] - 1) - self.misalignment
        return (end - np.asarray(X, dtype=float).ravel()) / self.step

    def lookup(self, units: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The record of ``units`` at track positions ``X``, linear between samples.

        Parameters
        ----------
        units : numpy.ndarray of int, shape (k,)
            Which unit's record each row reads.
        X : numpy.ndarray, shape (k, m)
            Track positions [m].

        Returns
        -------
        values : numpy.ndarray, shape (k, m)
            The record there [m/s or m] (0 where not known).
        known : numpy.ndarray of bool, shape (k, m)
            Where the record covers the position (both neighbouring samples known).
        """
        units = np.asarray(units, dtype=int).ravel()
        X = np.asarray(X, dtype=float).reshape(units.size, -1)
        f = (X + self.misalignment - self.x_start[units, None]) / self.step
        T = self.values.shape[0]
        inside = (f >= -1e-9) & (f <= T - 1 + 1e-9)  # a record's ends, to rounding
        j = np.clip(np.floor(f).astype(np.int64), 0, T - 2)
        w = np.clip(f - j, 0.0, 1.0)
        u = np.broadcast_to(units[:, None], j.shape)
        known = inside & self.known[j, u] & self.known[j + 1, u]
        val = (1.0 - w) * self.values[j, u] + w * self.values[j + 1, u]
        return np.where(known, val, 0.0), known


class ProfileStore:
    """The guideway as a function of track position, as the units passing it reported it.

    Parameters
    ----------
    resolution : float
        Cell length of the store [m]; reads interpolate linearly between cells.
    capacity : float
        Track length the ring buffer holds [m]; older cells are forgotten (unknown again). It must
        exceed the vehicle's length plus the reach of the longest horizon.
    n_reporters : int, optional
        Keep one profile per reporter (what each unit itself saw) instead of one shared profile
        in which the most recent report wins; ``lookup`` then needs ``reporter``.

    Notes
    -----
    Each call of ``report`` gives every reporter's position and value; the store remembers each
    reporter's previous report and fills the cells passed since, by linear interpolation between
    the two reports. A first report (or a reporter that has not moved by a cell) writes nothing:
    a single point is not a profile. Cells written later overwrite earlier ones; a shared store
    remembers which reporter wrote each cell (``writers``).
    """

    def __init__(self, resolution: float = 0.05, capacity: float = 400.0,
                 n_reporters: int | None = None) -> None:
        if not (resolution > 0.0 and capacity > 2.0 * resolution):
            raise ValueError(f"need resolution > 0 m and capacity > 2 resolution, got "
                             f"{resolution!r}, {capacity!r}")
        if n_reporters is not None and n_reporters < 1:
            raise ValueError(f"n_reporters must be >= 1, got {n_reporters!r}")
        self.resolution = float(resolution)
        self.n_cells = int(np.ceil(capacity / resolution))
        self.n_reporters = n_reporters
        size = self.n_cells * (n_reporters or 1)
        self._idx = np.full(size, np.iinfo(np.int64).min, dtype=np.int64)
        self._val = np.zeros(size)
        self._who = np.full(size, -1, dtype=np.int64)
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    def reset(self) -> None:
        """Forget everything (before a ride)."""
        self._idx[:] = np.iinfo(np.int64).min
        self._who[:] = -1
        self._last = None

    def report(self, X: np.ndarray, d: np.ndarray) -> None:
        """Reporters at track positions ``X`` [m] saw the guideway ``d`` [m] (both shape (n,),
        the same reporters in the same order at every call)."""
        X = np.asarray(X, dtype=float).ravel()
        d = np.asarray(d, dtype=float).ravel()
        last, self._last = self._last, (X.copy(), d.copy())
        if last is None:
            return
        Xp, dp = last
        if Xp.shape != X.shape:
            raise ValueError(f"report: {X.shape[0]} reporters after {Xp.shape[0]} before")
        if self.n_reporters is not None and X.size != self.n_reporters:
            raise ValueError(f"report: {X.size} reporters to a store of {self.n_reporters}")
        ok = np.isfinite(X) & np.isfinite(Xp) & np.isfinite(d) & np.isfinite(dp) & (X != Xp)
        h = self.resolution
        lo, hi = np.minimum(Xp, X), np.maximum(Xp, X)
        j0 = np.floor(lo / h).astype(np.int64) + 1
        j1 = np.floor(hi / h).astype(np.int64)
        counts = np.where(ok, np.maximum(j1 - j0 + 1, 0), 0)
        total = int(counts.sum())
        if total == 0:
            return
        who = np.repeat(np.arange(X.size), counts)
        start = np.repeat(np.cumsum(counts) - counts, counts)
        j = j0[who] + (np.arange(total) - start)
        w = (j * h - Xp[who]) / (X[who] - Xp[who])
        cell = j % self.n_cells
        if self.n_reporters is not None:
            cell = cell + who * self.n_cells
        self._idx[cell] = j
        self._val[cell] = dp[who] + w * (d[who] - dp[who])
        self._who[cell] = who

    def _cells(self, X: np.ndarray, reporter: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Cell indices j0 around ``X``, their slots c0, c1 in the buffer, the weight of c1 and
        where ``X`` is finite."""
        f = np.asarray(X, dtype=float) / self.resolution
        finite = np.isfinite(f)
        j0 = np.floor(np.where(finite, f, 0.0)).astype(np.int64)
        c0, c1 = j0 % self.n_cells, (j0 + 1) % self.n_cells
        if self.n_reporters is not None:
            if reporter is None:
                raise ValueError("a store of one profile per reporter needs the reporter")
            base = np.asarray(reporter, dtype=np.int64) * self.n_cells
            c0, c1 = c0 + base, c1 + base
        elif reporter is not None:
            raise ValueError("a shared store has no profile per reporter")
        return j0, c0, c1, f - j0, finite

    def lookup(self, X: np.ndarray, reporter: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """The stored guideway at track positions ``X`` [m] (any shape).

        Parameters
        ----------
        X : numpy.ndarray
            Track positions [m].
        reporter : numpy.ndarray of int, optional
            With ``n_reporters``: whose profile to read, broadcastable to ``X`` (a reporter index
            < 0 reads nothing).

        Returns
        -------
        d : numpy.ndarray, shape of ``X``
            Guideway [m], NaN where not known.
        known : numpy.ndarray of bool, shape of ``X``
            Both neighbouring cells hold a report.
        """
        j0, c0, c1, w, finite = self._cells(X, reporter)
        known = finite & (self._idx[c0] == j0) & (self._idx[c1] == j0 + 1)
        if reporter is not None:
            known &= np.asarray(reporter) >= 0
            c0, c1 = np.where(known, c0, 0), np.where(known, c1, 0)
        d = np.where(known, (1.0 - w) * self._val[c0] + w * self._val[c1], np.nan)
        return d, known

    def cells(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The two cells a shared store's ``lookup`` interpolates at ``X`` [m] (any shape):
        their positions [m] (j0 h, shape of ``X``), values [m] and writers (the reporter index,
        -1 where a cell holds nothing of this position), each of shape ``X.shape + (2,)``, and
        the weight of the second cell (shape of ``X``)."""
        j0, c0, c1, w, finite = self._cells(X, None)
        j = np.stack([j0, j0 + 1], axis=-1)
        c = np.stack([c0, c1], axis=-1)
        held = finite[..., None] & (self._idx[c] == j)
        return (j * self.resolution, np.where(held, self._val[c], np.nan),
                np.where(held, self._who[c], -1), w)


class VehiclePreview:
    """Preview from the units ahead: each sample, read every unit's horizon, then the reports.

    Parameters
    ----------
    node_times : numpy.ndarray, shape (N + 1,)
        The units' shooting-node times [s] (all units share one grid).
    speed : float
        Vehicle speed [m/s]: node k of a unit at X lies at X + speed tau_k.
    store : ProfileStore, optional
        Where the reports go (default a new one; its capacity must cover the vehicle and the
        horizon's reach).
    span : float, optional
        Girder span L [m] of flexible girders, for the span correction (see Notes); None: none.
    one_source : bool
        Every unit reads the reports of one unit (``sources``: the nearest ahead that has passed
        its whole horizon) instead of the most recent report of each cell: the horizon then has
        no steps where two reporters' estimation offsets meet.
    smoothing : int
        Each unit reports the mean of its last ``smoothing`` estimates at the mean of their
        positions (a moving average along the track, centred, so without a lag in position):
        the estimates' sample-to-sample noise would otherwise become noise in the rates.
    reports : {"position", "rate"}
        What the units report and the store keeps (the class default ``position``; the shipped
        parameter file's ``[preview] vehicle_reports`` is ``rate``): the guideway d_gw they
        passed [m], whose differences along the track become the horizon's rates, or their
        estimate of its rate d_gw_dot [m/s], which the horizon integrates from the unit's own
        d_gw (``integrated_horizon``). A filter's rate estimate is not the difference of its position
        estimates (docs/preview.md): with ``rate`` the horizon takes the rates directly.
    rate_mean : int
        With ``reports = "rate"``: each unit reports its rate estimate less that estimate's
        running mean (two exponential means in a row, each over this many samples; 0: none).
        The true guideway rate has no mean over a second at speed (girders and irregularities
        repeat within metres), but a filter's estimate can carry a slowly wandering one: the
        common motion of magnet and guideway that the gap sensor cannot see. Of the girder
        band, (1 / (w T))^2 leaks into the mean: 0.06 % at 6.7 Hz with T = 1 s.
    body_shapes : numpy.ndarray, shape (n, n_shapes), optional
        The car bodies' rigid-body shapes at the units
        (``maglev.vehicle.multibody.layout.body_shapes``). Given, every horizon also carries each
        unit's local part of the guideway ahead (``SharedBody``: what the bodies do not feel
        when every magnet follows its guideway), for controllers whose body rides on the whole
        vehicle's suspension (``[preview] vehicle_body = "shared"``). A unit whose horizon is not
        wholly known then gets none of it (the paper's constant guideway): with the local gap
        reference its known prefix, which grows and shrinks by a node from sample to sample,
        stepped its gap reference there (a 340 Hz line in unit 2's voltage on perfect state).
    felt_mean : int
        With ``body_shapes``: the gap also takes up the part of the guideway the bodies feel
        that has already arrived. ``report`` takes every unit's guideway estimate, fits it by the
        shapes (``SharedBody.felt``) and keeps that fit less its running mean (two exponential
        means in a row, each over this many samples: the high-pass 1 - 1 / (1 + j w T)^2 with T
        this many samples, at 1 ms and 40 samples 0.48 at 1 Hz and 1.15 at 6.7 Hz, the
        girder-passing frequency at 600 km/h); every horizon then carries minus it at all nodes
        as a fifth column, the unit's gap offset [m] (0: none, four columns). Without it the
        local gap reference starts at the nominal gap each sample, and the feedback makes the
        magnets follow again what the bodies feel.
    learn : bool
        The units read what the units ahead reported (default). False: nothing is stored, every
        horizon holds the guideway constant (the paper's assumption) and has no local part; with
        ``felt_mean`` only the gap offsets act, a coordination of the units without a preview.
    fit_entry : int
        With ``body_shapes``: over how many samples a unit whose horizon has become wholly known
        enters the bodies' fit, its weight rising linearly from 1 / fit_entry to 1
        (``SharedBody.local``). 1: at once. At the start of a ride groups of units enter
        together, and at once each got its whole local part in one sample (up to 0.9 mm over the
        horizon) and the others' fit changed with it: six units reached the voltage bound.
    ride_map : RideMap, optional
        What the units met on an earlier ride of the line: the ``map_units`` front-most units
        read their horizon from it (each its own record) instead of from the units ahead. The
        front units have none ahead, and the next few read units that met a girder less loaded
        by the vehicle than they will; without their horizon the front units stay out of the
        shared bodies' fit, which then holds most of the guideway of the units behind them.
    map_units : int
        With ``ride_map``: how many of the front-most units read it (0: none). Where the map
        does not cover a reader's whole horizon (past the recorded ride's end) it reads the
        store like the others; with ``body_shapes`` the local parts move from the fit with
        the readers to the fit without them over the last ``map_exit`` samples of the map, and
        a reader whose map has ended stays out of the fit.
    map_exit : int
        With ``ride_map`` and ``body_shapes``: over how many samples before the map ends its
        readers leave the fit. The front of the fit changes most then: unit 10's local part
        went from 0.7 to 0.1 mm; leaving at once, or over 20 samples, put units 10 and 11 at
        the voltage bound.

    Attributes
    ----------
    known_nodes : numpy.ndarray of int, shape (n,)
        After ``horizon``: nodes of each unit's horizon that came from the store (the rest held
        constant); 0 for a unit with no preview.
    corrected_nodes : numpy.ndarray of int, shape (n,)
        After ``horizon``: of those, the nodes the span correction reached (all or none of a
        unit's: a horizon half corrected would jump where the correction ends).
    fit_weights : numpy.ndarray, shape (n,)
        After ``horizon`` with ``body_shapes``: each unit's weight in the bodies' fit (0 for a
        unit without a whole horizon; see ``fit_entry``).
    on_map : numpy.ndarray of bool, shape (n,)
        After ``horizon``: the units whose horizon came from the ride map.

    Notes
    -----
    Flexible girders deflect under the moving vehicle, so a unit meets a track position at a
    different deflection than the unit ahead that reported it: the girder is loaded by more of
    the vehicle, or relaxing behind it. At constant speed over identical girders that difference
    repeats girder after girder, and the rigid irregularity is the same for every unit. With
    ``span`` the stored value at X, reported by unit j, is corrected by what the two units saw one
    span earlier,

        d_i(X) = d_j(X) + (h_i(X - L) - h_j(X - L)),

    h_u the profile unit u itself reported (one ``ProfileStore`` per unit): the irregularity
    cancels in the bracket, what is left is the difference of the girder's deflection under unit
    i and under unit j. Where either unit has no report of X - L (the first girder of a ride), the
    unit's horizon is the plain stored one.
    """

    def __init__(self, node_times: np.ndarray, speed: float, store: ProfileStore | None = None,
                 span: float | None = None, one_source: bool = False, smoothing: int = 1,
                 reports: str = "position", rate_mean: int = 0,
                 body_shapes: np.ndarray | None = None, felt_mean: int = 0,
                 learn: bool = True, fit_entry: int = 1, ride_map: RideMap | None = None,
                 map_units: int = 0, map_exit: int = 1) -> None:
        if reports not in ("position", "rate"):
            raise ValueError(f"reports must be 'position' or 'rate', got {reports!r}")
        self.reports = reports
        self.node_times = np.asarray(node_times, dtype=float)
        self.speed = float(speed)
        self.store = store or ProfileStore()
        if span is not None and not span > 0.0:
            raise ValueError(f"span must be > 0 m, got {span!r}")
        self.span = None if span is None else float(span)
        self.one_source = bool(one_source)
        if smoothing < 1:
            raise ValueError(f"smoothing must be >= 1 sample, got {smoothing!r}")
        self.smoothing = int(smoothing)
        if rate_mean < 0:
            raise ValueError(f"rate_mean must be >= 0 samples, got {rate_mean!r}")
        self.rate_mean = int(rate_mean)
        self._mean: np.ndarray | None = None
        self._recent: list[tuple[np.ndarray, np.ndarray]] = []
        self._lag = 0.0
        self._own: ProfileStore | None = None
        self.known_nodes = np.zeros(0, dtype=int)
        self.corrected_nodes = np.zeros(0, dtype=int)
        self.body = None if body_shapes is None else SharedBody(body_shapes)
        if felt_mean < 0:
            raise ValueError(f"felt_mean must be >= 0 samples, got {felt_mean!r}")
        if felt_mean and self.body is None:
            raise ValueError("felt_mean needs the car bodies' shapes (body_shapes)")
        self.felt_mean = int(felt_mean)
        self.learn = bool(learn)
        if fit_entry < 1:
            raise ValueError(f"fit_entry must be >= 1 sample, got {fit_entry!r}")
        self.fit_entry = int(fit_entry)
        if map_units < 0:
            raise ValueError(f"map_units must be >= 0, got {map_units!r}")
        if ride_map is not None and ride_map.rates != (reports == "rate"):
            raise ValueError(f"the ride map holds {'rates' if ride_map.rates else 'positions'}, "
                             f"the units report {reports}s")
        self.ride_map = ride_map
        self.map_units = int(map_units) if ride_map is not None else 0
        if map_exit < 1:
            raise ValueError(f"map_exit must be >= 1 sample, got {map_exit!r}")
        self.map_exit = int(map_exit)
        self._whole_for: np.ndarray | None = None
        self._readers = np.zeros(0, dtype=bool)
        self.fit_weights = np.zeros(0)
        self.on_map = np.zeros(0, dtype=bool)
        self._map_left = np.zeros(0)
        self._felt_means: np.ndarray | None = None
        self._gap_offset: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the reports (before a ride)."""
        self.store.reset()
        self._own = None
        self._recent = []
        self._lag = 0.0
        self._mean = None
        self._felt_means = None
        self._gap_offset = None
        self._whole_for = None

    def _own_profiles(self, n: int) -> ProfileStore:
        """One profile per unit, over a span, the horizon's reach and 20 m of unit spacing."""
        if self._own is None or self._own.n_reporters != n:
            reach = self.speed * float(self.node_times[-1])
            self._own = ProfileStore(self.store.resolution, (self.span or 0.0) + reach + 20.0, n)
        return self._own

    def sources(self, X: np.ndarray) -> np.ndarray:
        """With ``one_source``: the unit whose own reports each unit reads, shape (n,): the
        nearest unit ahead whose reports cover the whole horizon (its reach, two cells and how far
        smoothed reports lag behind the unit), else the front-most unit ahead of it; -1 for a
        unit with none ahead."""
        X = np.asarray(X, dtype=float).ravel()
        reach = self.speed * float(self.node_times[-1]) + 2.0 * self.store.resolution + self._lag
        ahead = X[None, :] - X[:, None]  # (i, j): how far unit j rides ahead of unit i
        covers = np.where(ahead >= reach, ahead, np.inf)
        nearest = np.argmin(covers, axis=1)
        front = np.argmax(ahead, axis=1)
        src = np.where(np.isfinite(covers.min(axis=1)), nearest, front)
        return np.where(ahead[np.arange(X.size), src] > 0.0, src, -1)

    def _one_source(self, X: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The horizon read from one unit's own reports (``sources``), span-corrected with the
        two units' own reports one span earlier when ``span`` is set (all of a unit's known
        horizon, or none of it)."""
        own = self._own
        if own is None:
            return np.full(pos.shape, np.nan), np.zeros(pos.shape, dtype=bool)
        src = self.sources(X)[:, None]
        stored, known = own.lookup(pos, src)
        if self.span is not None:
            mine, ok_m = own.lookup(pos - self.span, np.arange(pos.shape[0])[:, None])
            theirs, ok_t = own.lookup(pos - self.span, src)
            stored = self._corrected_where_whole(stored, known, stored + mine - theirs, ok_m & ok_t)
        return stored, known

    def _corrected_where_whole(self, stored: np.ndarray, known: np.ndarray, fixed: np.ndarray,
                               ok: np.ndarray) -> np.ndarray:
        """``fixed`` in place of ``stored`` (both (n, N + 1) [m]) for the units whose whole known
        horizon (the prefix of ``known``) it covers (``ok``), ``stored`` for the others: a horizon
        half corrected would jump where the correction ends. Sets ``corrected_nodes``."""
        prefix = np.cumprod(known, axis=1).astype(bool)
        whole = np.all(ok | ~prefix, axis=1, keepdims=True) & prefix
        self.corrected_nodes = whole.sum(axis=1)
        return np.where(whole, fixed, stored)

    def _span_corrected(self, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The stored guideway at node positions ``pos`` (n, N + 1) [m] with the span correction
        of the Notes, and where it was possible."""
        own = self._own
        if own is None:
            return np.full(pos.shape, np.nan), np.zeros(pos.shape, dtype=bool)
        x, val, who, w = self.store.cells(pos)
        me = np.broadcast_to(np.arange(pos.shape[0])[:, None, None], x.shape)
        mine, ok_m = own.lookup(x - self.span, me)
        theirs, ok_t = own.lookup(x - self.span, who)
        fixed = val + mine - theirs
        ok = (ok_m & ok_t).all(axis=-1)
        d = (1.0 - w) * fixed[..., 0] + w * fixed[..., 1]
        return np.where(ok, d, np.nan), ok

    def map_readers(self, X: np.ndarray) -> np.ndarray:
        """Which units read the ride map (bool, shape (n,)): the ``map_units`` front-most by
        track position ``X`` (n,) [m]."""
        X = np.asarray(X, dtype=float).ravel()
        ahead = (X[None, :] > X[:, None]).sum(axis=1)
        return ahead < self.map_units

    def _from_map(self, X: np.ndarray, pos: np.ndarray, stored: np.ndarray, known: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
        """``stored`` and ``known`` (n, N + 1) with the rows of the map readers whose whole
        horizon the ride map covers read from it at the node positions ``pos`` (n, N + 1) [m]
        (the others keep the store's). Sets ``on_map`` and ``_map_left``."""
        readers = self._readers = self.map_readers(X)
        if self.ride_map.n_units != X.size:
            raise ValueError(f"the ride map has {self.ride_map.n_units} units, the vehicle {X.size}")
        units = np.flatnonzero(readers)
        m_stored, m_known = self.ride_map.lookup(units, pos[readers])
        covered = m_known.all(axis=1)
        self.on_map = np.zeros(X.size, dtype=bool)
        self.on_map[units[covered]] = True
        self._map_left = np.full(X.size, np.inf)
        self._map_left[units] = self.ride_map.remaining(units, pos[readers, -1])
        stored, known = np.array(stored, dtype=float), np.array(known, dtype=bool)
        stored[self.on_map], known[self.on_map] = m_stored[covered], m_known[covered]
        return stored, known

    def _fit_weights(self, whole: np.ndarray) -> np.ndarray:
        """Each unit's weight in the bodies' fit (n,): the samples in a row its horizon has been
        whole over ``fit_entry``; 0 for a map reader whose map has ended (it stays out)."""
        if self._whole_for is None or self._whole_for.shape != whole.shape:
            self._whole_for = np.zeros(whole.shape, dtype=int)
        self._whole_for = np.where(whole, self._whole_for + 1, 0)
        w = np.minimum(self._whole_for / self.fit_entry, 1.0)
        if self.map_units:
            ended = self._readers & ~self.on_map & (self._map_left < 0)  # stays so: X grows
            w = np.where(ended, 0.0, w)
        return w

    def _local(self, d_nodes: np.ndarray) -> np.ndarray:
        """The local parts (n, N + 1) [m] (``SharedBody.local`` with ``fit_weights``); over the
        last ``map_exit`` samples of the ride map, blended linearly into those without its
        readers, so that the fit of the units behind moves from the one to the other at an even
        pace (a reader's weight ramped down instead moved it mostly in the last few samples:
        the readers dominate the fit at the vehicle's front end)."""
        local = self.body.local(d_nodes, self.known_nodes, self.fit_weights)
        leaving = self.on_map & (self._map_left < self.map_exit) if self.map_units else None
        if leaving is None or not leaving.any():
            return local
        a = float(np.clip(self._map_left[leaving].min() / self.map_exit, 0.0, 1.0))
        without = self.body.local(d_nodes, self.known_nodes,
                                  np.where(leaving, 0.0, self.fit_weights))
        return a * local + (1.0 - a) * without

    def horizon(self, X: np.ndarray, d_anchor: np.ndarray) -> np.ndarray:
        """Each unit's stage parameters from what the units reported up to the last sample (the
        map readers' from the ride map).

        Parameters
        ----------
        X : numpy.ndarray, shape (n,)
            Track positions of the units' magnets now [m].
        d_anchor : numpy.ndarray, shape (n,)
            The guideway at each magnet now [m] the horizon starts from (``anchored_horizon``).
            The controllers use only the rates and the increments from node 0 (the held body
            reference), which do not depend on it.

        Returns
        -------
        numpy.ndarray, shape (n, N + 1, 2), (n, N + 1, 4) with ``body_shapes``, (n, N + 1, 5)
        with ``felt_mean`` as well
            ``[d_gw_k, d_gw_dot_k]`` per unit and node [m, m/s] (``stage_parameters``), and with
            ``body_shapes`` ``[d_local_k, d_local_dot_k]`` [m, m/s], the local part
            (``SharedBody.local``) and its interval rates; with ``felt_mean`` the gap offset
            [m]: minus the arrived felt part less its running mean, the same at every node (zero
            before the first ``report`` with the guideway).
        """
        X = np.asarray(X, dtype=float).ravel()
        d_anchor = np.asarray(d_anchor, dtype=float).ravel()
        pos = X[:, None] + self.speed * self.node_times[None, :]
        if self.one_source:
            stored, known = self._one_source(X, pos)
        else:
            stored, known = self.store.lookup(pos)
            if self.span is not None:
                stored = self._corrected_where_whole(stored, known, *self._span_corrected(pos))
        if self.map_units:
            stored, known = self._from_map(X, pos, stored, known)
        self.known_nodes = np.cumprod(known, axis=1).sum(axis=1)
        if self.body is not None:  # with a shared body a unit previews all its horizon or nothing
            whole = self.known_nodes >= self.node_times.size
            known = known & whole[:, None]
            self.known_nodes = np.where(whole, self.known_nodes, 0)
        if self.reports == "rate":
            d_nodes = integrated_horizon(d_anchor, stored, known, self.node_times)
        else:
            d_nodes = anchored_horizon(d_anchor, stored, known)
        P = stage_parameters(d_nodes, self.node_times)
        if self.body is None:
            return P
        if not self.map_units:
            self.on_map = np.zeros(X.size, dtype=bool)
        self.fit_weights = self._fit_weights(whole)
        local = self._local(d_nodes)
        P = np.concatenate([P, stage_parameters(local, self.node_times)], axis=-1)
        if not self.felt_mean:
            return P
        g = np.zeros(X.size) if self._gap_offset is None else self._gap_offset
        return np.concatenate([P, np.broadcast_to(g[:, None, None], P.shape[:2] + (1,))], axis=-1)

    def _felt_arrived(self, guideway: np.ndarray) -> None:
        """The gap offsets (``felt_mean``) from every unit's guideway estimate now (n,) [m]: minus
        its fit by the shapes less two running means of that fit; a unit without a finite
        estimate keeps its means and gets no offset."""
        f = self.body.felt(guideway)
        ok = np.isfinite(f)
        if self._felt_means is None or self._felt_means.shape != (2,) + f.shape:
            self._felt_means = np.where(ok, f, 0.0)[None, :].repeat(2, axis=0)
        mean = _follow_two_means(self._felt_means, f, self.felt_mean)
        self._gap_offset = np.where(ok, mean - f, 0.0)

    def report(self, X: np.ndarray, d_est: np.ndarray, guideway: np.ndarray | None = None
               ) -> None:
        """Every unit reports its guideway estimate ``d_est`` at its track position ``X`` [m]
        (both shape (n,)): with ``reports = "position"`` the guideway its controller used this
        sample [m], with ``"rate"`` its estimate of the guideway's rate [m/s] (the truth under
        perfect measurement, its estimator's otherwise). Call it after ``horizon`` of the same
        sample, so that a unit's own reports, with its own estimation error, never enter its own
        horizon: it reads only the units ahead. ``guideway`` (n,): the guideway each unit's
        controller used [m], for the gap offsets of ``felt_mean`` (ignored without it)."""
        if self.felt_mean and guideway is not None:
            self._felt_arrived(np.asarray(guideway, dtype=float).ravel())
        if not self.learn:
            return
        X = np.asarray(X, dtype=float).ravel()
        d_est = np.asarray(d_est, dtype=float).ravel()
        if self.rate_mean and self.reports == "rate":  # less each estimate's running mean
            if self._mean is None or self._mean.shape != (2,) + d_est.shape:
                self._mean = np.zeros((2,) + d_est.shape)
            # two exponential means in a row: little of the girder band leaks
            d_est = d_est - _follow_two_means(self._mean, d_est, self.rate_mean)
        if self.smoothing > 1:  # the mean of the last M reports, at the mean of their positions
            self._recent.append((X.copy(), d_est.copy()))
            if len(self._recent) > self.smoothing:
                self._recent.pop(0)
            if len(self._recent) < self.smoothing:
                return
            X_now = X
            X = np.mean([r[0] for r in self._recent], axis=0)
            d_est = np.mean([r[1] for r in self._recent], axis=0)
            self._lag = float(np.nanmax(np.abs(X_now - X), initial=0.0))
        self.store.report(X, d_est)
        if self.span is not None or self.one_source:
            self._own_profiles(X.size).report(X, d_est)

    def step(self, X: np.ndarray, d_est: np.ndarray, reported: np.ndarray | None = None
             ) -> np.ndarray:
        """``horizon(X, d_est)``, then ``report(X, reported)``: one call per sample where the
        estimate is known before the horizon is needed (a replay of a record).

        ``reported`` (n,): what the units report, default ``d_est`` [m]; with ``reports =
        "rate"`` it is required, the units' guideway rates [m/s]."""
        if reported is None and self.reports == "rate":
            raise ValueError("a preview of reported rates needs the rates: step(X, d, reported=rate)")
        P = self.horizon(X, d_est)
        self.report(X, d_est if reported is None else reported)
        return P


class GuidewayMap:
    """A stored map of a rigid guideway profile, with its error.

    ``d_map(X) = d_true(X + misalignment) + offset + n(X)``, n a white noise of standard deviation
    ``noise_std`` at every ``noise_spacing`` metres, interpolated linearly.

    Parameters
    ----------
    profile : GuidewayProfile
        The true rigid profile of the line.
    offset : float
        Constant error [m].
    noise_std : float
        Standard deviation of the noise samples [m].
    noise_spacing : float
        Track distance between noise samples [m].
    misalignment : float
        Position error [m]: the map is read this far ahead of the true position.
    seed : int
        Seed of the noise.
    x_range : tuple of float, optional
        Track interval the map covers [m]; default the profile's (needed finite with noise).
    """

    def __init__(self, profile: GuidewayProfile, *, offset: float = 0.0, noise_std: float = 0.0,
                 noise_spacing: float = 0.25, misalignment: float = 0.0, seed: int = 0,
                 x_range: tuple[float, float] | None = None) -> None:
        self.profile = profile
        self.offset = float(offset)
        self.noise_std = float(noise_std)
        self.noise_spacing = float(noise_spacing)
        self.misalignment = float(misalignment)
        lo, hi = profile.x_range if x_range is None else x_range
        self.x_range = (float(lo), float(hi))
        self._noise: np.ndarray | None = None
        if self.noise_std > 0.0:
            if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo and self.noise_spacing > 0):
                raise ValueError(f"a noisy map needs a finite track interval, got {self.x_range}")
            n = int(np.ceil((hi - lo) / self.noise_spacing)) + 2
            self._noise = self.noise_std * np.random.default_rng(seed).standard_normal(n)

    def at_position(self, X: np.ndarray | float) -> np.ndarray:
        """The map's guideway [m] at track positions ``X`` [m] (shape of ``X``)."""
        X = np.asarray(X, dtype=float)
        d = np.asarray(self.profile.d_gw(X + self.misalignment), dtype=float) + self.offset
        if self._noise is not None:
            f = np.clip((X - self.x_range[0]) / self.noise_spacing, 0.0, self._noise.size - 1.000001)
            j = np.floor(f).astype(np.int64)
            w = f - j
            d = d + (1.0 - w) * self._noise[j] + w * self._noise[j + 1]
        return d


def guideway_map(profile: GuidewayProfile, error: PreviewParams,
                 x_range: tuple[float, float] | None = None) -> GuidewayMap:
    """The map of ``profile`` with the error of a ``[preview]`` section."""
    return GuidewayMap(profile, offset=error.map_offset, noise_std=error.map_noise_std,
                       noise_spacing=error.map_noise_spacing, misalignment=error.map_misalignment,
                       seed=error.map_seed, x_range=x_range)


class MapPreview:
    """Preview from a stored map: each unit's horizon read from the map at its node positions.

    Parameters
    ----------
    gmap : GuidewayMap or GuidewayProfile
        The map (a ``GuidewayProfile`` is an error-free map).
    node_times : numpy.ndarray, shape (N + 1,)
        Shooting-node times [s].
    speed : float
        Vehicle speed [m/s].
    """

    def __init__(self, gmap: GuidewayMap | GuidewayProfile, node_times: np.ndarray,
                 speed: float) -> None:
        self.map = gmap
        self.node_times = np.asarray(node_times, dtype=float)
        self.speed = float(speed)
        n = self.node_times.size
        self.known_nodes = np.full(1, n, dtype=int)

    def _read(self, X: np.ndarray) -> np.ndarray:
        m = self.map
        return np.asarray(m.at_position(X) if isinstance(m, GuidewayMap) else m.d_gw(X), float)

    def reset(self) -> None:
        """Nothing to forget."""

    def horizon(self, X: np.ndarray, d_anchor: np.ndarray) -> np.ndarray:
        """Stage parameters (n, N + 1, 2) for units at ``X`` [m] anchored at ``d_anchor`` [m]
        (both shape (n,)); see ``VehiclePreview.horizon``."""
        X = np.asarray(X, dtype=float).ravel()
        d_anchor = np.asarray(d_anchor, dtype=float).ravel()
        stored = self._read(X[:, None] + self.speed * self.node_times[None, :])
        known = np.ones(stored.shape, dtype=bool)
        self.known_nodes = np.full(X.size, self.node_times.size, dtype=int)
        return stage_parameters(anchored_horizon(d_anchor, stored, known), self.node_times)

    def report(self, X: np.ndarray, d_est: np.ndarray, guideway: np.ndarray | None = None
               ) -> None:
        """Nothing to learn: the map is fixed."""

    def step(self, X: np.ndarray, d_est: np.ndarray) -> np.ndarray:
        """``horizon(X, d_est)`` (a map learns nothing from the reports)."""
        return self.horizon(X, d_est)
