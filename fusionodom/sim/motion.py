"""Ego and agent motion: planar paths from curvature profiles, timed by speed profiles.

Geometry and timing are kept apart, as a driver's route and his right foot are:

* A :class:`RoadPath` is a curve parametrised by arc length ``s`` (m), made of circular
  arcs of equal length ``ds``, each with its own constant curvature ``κ`` (1/m). Its
  heading obeys ``ψ' = κ`` and its position ``p' = (cos ψ, sin ψ)`` exactly inside each
  arc, so :meth:`RoadPath.pose` is exact at any ``s`` (not an interpolation).
* A :class:`SpeedProfile` gives the arc-length position ``s(t)`` of a vehicle along a
  path as a piecewise-constant-acceleration motion: knots ``(t_k, s_k, v_k, a_k)`` with
  ``s(t) = s_k + v_k τ + a_k τ² / 2`` and ``v(t) = v_k + a_k τ``, ``τ = t − t_k``.
* A :class:`VehicleMotion` is a path followed with a profile, optionally at a lateral
  offset ``d`` (m, to the right of the path) and facing backwards (oncoming traffic).

Frames follow ``docs/conventions.md``: world and body frames are x forward / y right,
yaw ``ψ`` positive clockwise seen from above, so positive curvature turns right.
Time is in seconds from the start of the route (``t = 0``); conversion from UNIX
microseconds happens in :mod:`fusionodom.sim.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.errors import SimulationError
from fusionodom.geometry import wrap_angle

__all__ = ["RoadPath", "SpeedProfile", "VehicleMotion", "arc_displacement", "plan_speed"]


def arc_displacement(
    heading: NDArray[np.float64], curvature: NDArray[np.float64], length: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Displacement ``(Δx, Δy)`` after moving ``length`` along an arc.

    The arc starts with heading ``ψ`` and has constant curvature ``κ``:
    ``Δx = L (cos ψ · S(κL) − sin ψ · C(κL))``, ``Δy = L (sin ψ · S(κL) + cos ψ · C(κL))``
    with ``S(θ) = sin θ / θ`` and ``C(θ) = (1 − cos θ) / θ``, written in forms that stay
    exact as ``κ → 0`` (a straight line).
    """
    th = curvature * length
    s_fac = np.sinc(th / np.pi)  # sin θ / θ
    c_fac = 0.5 * th * np.sinc(th / (2.0 * np.pi)) ** 2  # (1 − cos θ) / θ
    c, s = np.cos(heading), np.sin(heading)
    return length * (c * s_fac - s * c_fac), length * (s * s_fac + c * c_fac)


@dataclass(frozen=True, eq=False)
class RoadPath:
    """A planar curve of equal-length circular arcs.

    Attributes:
        s0: arc length of node 0 (m); may be negative (a lead-in before the route start).
        ds: length of every arc (m).
        x: ``(n + 1,)`` world x of the nodes (m).
        y: ``(n + 1,)`` world y of the nodes (m).
        heading: ``(n + 1,)`` heading of the nodes (rad, unwrapped, clockwise positive).
        curvature: ``(n,)`` constant curvature of each arc (1/m, positive turns right).
    """

    s0: float
    ds: float
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    heading: NDArray[np.float64]
    curvature: NDArray[np.float64]

    @classmethod
    def from_curvature(
        cls,
        knots_s: ArrayLike,
        knots_kappa: ArrayLike,
        *,
        s0: float,
        s1: float,
        ds: float = 0.25,
        start_pose: ArrayLike = (0.0, 0.0, 0.0),
    ) -> RoadPath:
        """Build a path from a piecewise-linear curvature profile ``κ(s)``.

        Each arc takes the profile's value at its midpoint (the mean of a linear profile
        over the arc), so the heading change over any whole knot interval equals the
        profile's integral up to rounding.

        Args:
            knots_s: increasing arc lengths of the profile knots (m).
            knots_kappa: curvature at each knot (1/m); constant beyond the ends.
            s0: arc length where the path starts (m).
            s1: arc length where it ends (m).
            ds: arc length of each piece (m).
            start_pose: world pose ``(x, y, ψ)`` at ``s = 0`` (not at ``s0``).
        """
        ks = np.asarray(knots_s, dtype=np.float64)
        kk = np.asarray(knots_kappa, dtype=np.float64)
        if ks.shape != kk.shape or ks.ndim != 1 or ks.size == 0:
            raise SimulationError("curvature knots: s and kappa must be 1-D arrays of equal length")
        if np.any(np.diff(ks) < 0):
            raise SimulationError("curvature knots: arc lengths must be increasing")
        if not (ds > 0 and s1 > s0):
            raise SimulationError(f"path: need ds > 0 and s1 > s0, got ds={ds}, [{s0}, {s1}]")
        n = int(np.ceil((s1 - s0) / ds))
        mids = s0 + (np.arange(n) + 0.5) * ds
        kappa = np.interp(mids, ks, kk)
        x, y, psi = cls._integrate(kappa, ds)
        # Re-anchor so that the pose at s = 0 is start_pose exactly.
        path = cls(s0=float(s0), ds=float(ds), x=x, y=y, heading=psi, curvature=kappa)
        p0 = path.pose(0.0)
        sx, sy, spsi = (float(v) for v in np.asarray(start_pose, dtype=np.float64))
        rot = spsi - p0[2]
        c, s = np.cos(rot), np.sin(rot)
        dx, dy = x - p0[0], y - p0[1]
        return cls(
            s0=float(s0),
            ds=float(ds),
            x=sx + c * dx - s * dy,
            y=sy + s * dx + c * dy,
            heading=psi + rot,
            curvature=kappa,
        )

    @staticmethod
    def _integrate(
        kappa: NDArray[np.float64], ds: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        n = kappa.size
        psi = np.zeros(n + 1)
        psi[1:] = np.cumsum(kappa * ds)
        dx, dy = arc_displacement(psi[:-1], kappa, np.full(n, ds))
        x = np.zeros(n + 1)
        y = np.zeros(n + 1)
        x[1:] = np.cumsum(dx)
        y[1:] = np.cumsum(dy)
        return x, y, psi

    @property
    def s1(self) -> float:
        """Arc length of the last node (m)."""
        return self.s0 + self.curvature.size * self.ds

    def _cell(self, s: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        n = np.clip(np.floor((s - self.s0) / self.ds).astype(np.intp), 0, self.curvature.size - 1)
        return n, s - (self.s0 + n * self.ds)

    def pose(self, s: ArrayLike) -> NDArray[np.float64]:
        """World pose ``(..., 3)`` = ``(x, y, ψ)`` at arc length ``s`` (m), exact.

        Outside ``[s0, s1]`` the first or last arc is continued.
        """
        s = np.asarray(s, dtype=np.float64)
        n, tau = self._cell(s)
        k = self.curvature[n]
        psi0 = self.heading[n]
        dx, dy = arc_displacement(psi0, k, tau)
        return np.stack([self.x[n] + dx, self.y[n] + dy, psi0 + k * tau], axis=-1)

    def curvature_at(self, s: ArrayLike) -> NDArray[np.float64]:
        """Curvature ``κ(s)`` (1/m) of the arc containing ``s``."""
        n, _ = self._cell(np.asarray(s, dtype=np.float64))
        return self.curvature[n]

    def offset_pose(self, s: ArrayLike, d: float) -> NDArray[np.float64]:
        """Pose of the point ``d`` metres to the right of the path at ``s``."""
        p = self.pose(s)
        psi = p[..., 2]
        return np.stack([p[..., 0] - d * np.sin(psi), p[..., 1] + d * np.cos(psi), psi], axis=-1)

    def samples(self, step: float = 1.0) -> NDArray[np.float64]:
        """``(M, 3)`` poses every ``step`` metres from ``s0`` to ``s1``."""
        return self.pose(np.arange(self.s0, self.s1 + 1e-9, step))


@dataclass(frozen=True, eq=False)
class SpeedProfile:
    """Arc-length position along a path as a piecewise-constant-acceleration motion.

    Attributes:
        t: ``(K,)`` knot times (s), increasing; the motion before ``t[0]`` extends the
            first piece backwards and after ``t[-1]`` the last piece forwards.
        s: ``(K,)`` arc length at each knot (m).
        v: ``(K,)`` speed ``ds/dt`` at each knot (m/s); negative drives towards lower ``s``.
        a: ``(K,)`` constant acceleration from knot k to k+1 (m/s²).
    """

    t: NDArray[np.float64]
    s: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]

    @classmethod
    def constant(cls, speed: float, *, s_at_zero: float = 0.0) -> SpeedProfile:
        """Constant speed (m/s) with ``s(0) = s_at_zero``."""
        return cls(
            t=np.array([0.0]),
            s=np.array([float(s_at_zero)]),
            v=np.array([float(speed)]),
            a=np.array([0.0]),
        )

    @classmethod
    def from_speed_knots(
        cls, times: ArrayLike, speeds: ArrayLike, *, s_at_zero: float = 0.0
    ) -> SpeedProfile:
        """Speeds at given times (s, m/s), linear in between (constant acceleration).

        ``times`` must start at 0 and increase; the last speed is held afterwards.
        """
        tt = np.asarray(times, dtype=np.float64)
        vv = np.asarray(speeds, dtype=np.float64)
        if tt.ndim != 1 or tt.shape != vv.shape or tt.size == 0 or tt[0] != 0.0:
            raise SimulationError("speed knots: times must be a 1-D array starting at 0")
        if np.any(np.diff(tt) <= 0):
            raise SimulationError("speed knots: times must increase strictly")
        a = np.zeros_like(vv)
        a[:-1] = np.diff(vv) / np.diff(tt)
        s = np.empty_like(vv)
        s[0] = s_at_zero
        s[1:] = s_at_zero + np.cumsum(0.5 * (vv[:-1] + vv[1:]) * np.diff(tt))
        return cls(t=tt, s=s, v=vv, a=a)

    def _piece(self, t: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 1)
        return k, t - self.t[k]

    def s_at(self, t: ArrayLike) -> NDArray[np.float64]:
        """Arc length ``s(t)`` (m)."""
        k, tau = self._piece(np.asarray(t, dtype=np.float64))
        return self.s[k] + self.v[k] * tau + 0.5 * self.a[k] * tau * tau

    def v_at(self, t: ArrayLike) -> NDArray[np.float64]:
        """Speed ``ds/dt`` (m/s)."""
        k, tau = self._piece(np.asarray(t, dtype=np.float64))
        return self.v[k] + self.a[k] * tau

    def a_at(self, t: ArrayLike) -> NDArray[np.float64]:
        """Acceleration ``d²s/dt²`` (m/s²)."""
        k, _ = self._piece(np.asarray(t, dtype=np.float64))
        return self.a[k]

    def shifted(self, ds: float) -> SpeedProfile:
        """The same motion ``ds`` metres further along (a follower uses ``ds < 0``)."""
        return SpeedProfile(t=self.t, s=self.s + ds, v=self.v, a=self.a)

    @property
    def end_time(self) -> float:
        """Time of the last knot (s)."""
        return float(self.t[-1])


def plan_speed(
    s_grid: ArrayLike,
    v_max: ArrayLike,
    *,
    accel: float = 1.5,
    decel: float = 2.5,
    v_start: float = 0.0,
    stops: tuple[tuple[float, float], ...] = (),
    t_start_dwell: float = 0.0,
) -> SpeedProfile:
    """Time a drive along ``s_grid`` under speed limits and comfortable accelerations.

    The classic two-pass velocity planner: a forward pass limits acceleration
    (``v²_{i+1} ≤ v²_i + 2·accel·Δs``), a backward pass limits braking
    (``v²_i ≤ v²_{i+1} + 2·decel·Δs``). Between grid nodes ``v²`` is linear in ``s``,
    i.e. the acceleration is constant, so every piece is exact.

    Args:
        s_grid: increasing arc lengths (m), e.g. every metre.
        v_max: speed limit at each node (m/s), from the road and its curvature.
        accel: largest acceleration (m/s²).
        decel: largest braking deceleration (m/s², positive).
        v_start: speed at ``s_grid[0]`` (m/s).
        stops: ``(s, dwell_s)`` pairs: come to a standstill at ``s`` and wait.
        t_start_dwell: standstill before moving off (s); requires ``v_start == 0``.

    Returns:
        The profile, with ``t = 0`` at the start (including the start dwell).
    """
    sg = np.asarray(s_grid, dtype=np.float64)
    vm = np.maximum(np.asarray(v_max, dtype=np.float64), 0.0).copy()
    if sg.ndim != 1 or sg.size < 2 or vm.shape != sg.shape or np.any(np.diff(sg) <= 0):
        raise SimulationError("plan_speed: s_grid must be increasing with one v_max per node")
    dwell = np.zeros(sg.size)
    for s_stop, t_stop in stops:
        i = int(np.argmin(np.abs(sg - s_stop)))
        if 0 < i < sg.size - 1:
            vm[i] = 0.0
            dwell[i] += float(t_stop)
    vm[0] = min(vm[0], v_start)
    if t_start_dwell > 0:
        if v_start != 0.0:
            raise SimulationError("plan_speed: a start dwell needs v_start = 0")
        dwell[0] += t_start_dwell
    dsg = np.diff(sg)
    v = vm.copy()
    for i in range(sg.size - 1):  # sequential by nature (each node depends on the last)
        v[i + 1] = min(v[i + 1], np.sqrt(v[i] ** 2 + 2 * accel * dsg[i]))
    for i in range(sg.size - 2, -1, -1):
        v[i] = min(v[i], np.sqrt(v[i + 1] ** 2 + 2 * decel * dsg[i]))
    # Two zero-speed nodes in a row would never be left; the planner cannot make those
    # because accel > 0, but a v_max of 0 in two consecutive nodes can.
    both_zero = (v[:-1] <= 0) & (v[1:] <= 0)
    if np.any(both_zero):
        raise SimulationError("plan_speed: the speed limit is zero over a whole interval")
    dt = 2.0 * dsg / (v[:-1] + v[1:])
    acc = (v[1:] ** 2 - v[:-1] ** 2) / (2.0 * dsg)
    # Knots: one per grid node, plus a zero-acceleration dwell knot where the car waits.
    ts, ss, vs, as_ = [], [], [], []
    t = 0.0
    for i in range(sg.size):
        if dwell[i] > 0:
            ts.append(t)
            ss.append(sg[i])
            vs.append(0.0)
            as_.append(0.0)
            t += dwell[i]
        ts.append(t)
        ss.append(sg[i])
        vs.append(v[i])
        as_.append(acc[i] if i < sg.size - 1 else 0.0)
        if i < sg.size - 1:
            t += dt[i]
    return SpeedProfile(t=np.array(ts), s=np.array(ss), v=np.array(vs), a=np.array(as_))


@dataclass(frozen=True, eq=False)
class VehicleMotion:
    """A vehicle following a path with a speed profile.

    Attributes:
        path: the road (or lane) centre line.
        profile: arc length along ``path`` versus time.
        offset_m: lateral offset to the right of the path (m).
        backwards: the vehicle faces towards decreasing ``s`` (oncoming traffic);
            its profile then has negative speeds.
    """

    path: RoadPath
    profile: SpeedProfile
    offset_m: float = 0.0
    backwards: bool = False

    def pose(self, t: ArrayLike) -> NDArray[np.float64]:
        """World pose ``(..., 3)`` of the body at time ``t`` (s), heading wrapped."""
        s = self.profile.s_at(t)
        p = self.path.offset_pose(s, self.offset_m) if self.offset_m else self.path.pose(s)
        if self.backwards:
            p[..., 2] = p[..., 2] + np.pi
        p[..., 2] = wrap_angle(p[..., 2])
        return p

    def world_velocity(self, t: ArrayLike) -> NDArray[np.float64]:
        """World-frame velocity ``(..., 2)`` (m/s) of the body origin.

        For a point ``d`` to the right of the path, ``dp/dt = (1 − κ d) · ṡ · (cos ψ, sin ψ)``.
        """
        t = np.asarray(t, dtype=np.float64)
        s = self.profile.s_at(t)
        sdot = self.profile.v_at(t)
        p = self.path.pose(s)
        k = self.path.curvature_at(s)
        speed = (1.0 - k * self.offset_m) * sdot
        return np.stack([speed * np.cos(p[..., 2]), speed * np.sin(p[..., 2])], axis=-1)

    def body_velocity(self, t: ArrayLike) -> NDArray[np.float64]:
        """Body-frame ``(..., 3)`` = ``(v_x, v_y, yaw_rate)`` (m/s, m/s, rad/s).

        The vehicle does not slip sideways, so ``v_y = 0``; the yaw rate is
        ``κ(s) · ṡ`` (the same for a laterally offset follower of the path).
        """
        t = np.asarray(t, dtype=np.float64)
        s = self.profile.s_at(t)
        sdot = self.profile.v_at(t)
        k = self.path.curvature_at(s)
        vx = (1.0 - k * self.offset_m) * sdot
        if self.backwards:
            vx = -vx
        return np.stack([vx, np.zeros_like(vx), k * sdot], axis=-1)
