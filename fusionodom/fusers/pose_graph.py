"""``pose-graph``: a sliding-window GTSAM pose graph over the scan poses.

One ``Pose2`` node ``X_k`` per scan (in a sequence-local world frame, ``X_0`` fixed at
the identity by a tight prior). Per step, every valid estimate adds a factor on
``X_{k-1}, X_k`` with a noise model from its covariance, wrapped in a robust kernel
(Cauchy by default, or Huber), so one wrong estimate is down-weighted instead of
averaged in. A relative-pose (chord) estimate adds a ``BetweenFactorPose2`` with its
mean. An estimate whose translation is a twist ``ρ = v · dt`` (the Doppler velocity,
:func:`~fusionodom.fusers.selection.is_twist`) adds a :func:`twist_factor` instead,
error ``Log(X_{k-1}⁻¹ X_k) − (ρ, θ)`` on its observed components: the graph's own θ
bends ``ρ`` into the chord ``V(θ) ρ``, where a between factor would read the straight
displacement as the chord and pull the lateral motion by ``θ ρ_x / 2`` in turns. A
chord's covariance is converted from the estimate's parameters ``(t_x, t_y, θ)`` to
GTSAM's tangent space at the measurement (``Σ_ξ = Gᵀ Σ G``, ``G = blockdiag(R(θ), 1)``).
A component an estimator cannot observe (variance ≥ ``UNOBSERVED_VARIANCE / 10``) gets
variance :data:`WEAK_VARIANCE` and no correlation in its factor: very weak, but without
the 1e6 that would make the system numerically singular. Which components are observed
is tracked: an output component that no estimate observed in the current step (with
smoothness: in any step since :meth:`reset`, as the smoothness factors carry the twist
forward) is reported with variance ``UNOBSERVED_VARIANCE`` and no correlation.

Constant-velocity smoothness (optional, on by default): a factor on ``X_{k-2}, X_{k-1},
X_k`` with error ``log(X_{k-1}⁻¹ X_k) / dt_k − log(X_{k-2}⁻¹ X_{k-1}) / dt_{k-1}``, the
change of mean body twist between consecutive steps. For white acceleration of spectral
density ``σ²`` (``accel_noise``, the same model as the ``kalman`` fuser) this change has
covariance ``diag(σ²) (dt_{k-1} + dt_k) / 3``. It gives the robust kernels a third
opinion when the two estimators disagree, and carries the graph across steps with no
valid estimate (those also get a very weak "coast" factor so the graph stays connected).

Solving: GTSAM's ``IncrementalFixedLagSmoother`` (iSAM2 underneath) keeps the last
``window`` poses and marginalises older ones into a prior on the oldest kept pose, so
the cost per step is bounded; each step runs ``iterations`` iSAM2 updates. The output
is the smoothed latest relative pose ``X_{k-1}⁻¹ X_k`` with its marginal covariance,
from iSAM2's joint marginal of ``(X_{k-1}, X_k)`` pushed through the ``between``
Jacobians (first order) and back to parameter space.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import gtsam
import numpy as np
from gtsam.symbol_shorthand import X
from numpy.typing import NDArray

from fusionodom.core import Estimate, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.core.order import check_dt
from fusionodom.errors import CheckedSettings, setting
from fusionodom.fusers.configured import (
    ConfiguredFuser,
    accel_noise_option,
    estimator_names_option,
)
from fusionodom.fusers.selection import is_twist, observed_mask, usable_estimates
from fusionodom.geometry import exp, log
from fusionodom.registry import register_fuser

__all__ = [
    "PoseGraphConfig",
    "PoseGraphFuser",
    "ROBUST_KERNELS",
    "WEAK_VARIANCE",
    "robust_noise",
    "smoothness_factor",
    "twist_factor",
    "robust_weight",
    "tangent_covariance",
    "parameter_covariance",
]

#: Robust kernels and their default thresholds (95 % asymptotic efficiency constants).
ROBUST_KERNELS: Mapping[str, float | None] = {"cauchy": 2.3849, "huber": 1.345, "none": None}

# Prior sigma on the first pose: fixes the gauge, not a measurement (relative poses do
# not depend on it). Not tighter, to keep the information matrix well conditioned.
_ANCHOR_SIGMA = 1e-3

#: Variance (m², rad²) a factor gets along a component its estimator cannot observe:
#: "very weak" (σ = 10 m or rad) yet well conditioned next to σ ~ 1 cm measurements.
WEAK_VARIANCE = 1e2


@dataclass(frozen=True, kw_only=True)
class PoseGraphConfig(CheckedSettings):
    """Options of the ``pose-graph`` fuser.

    Attributes:
        estimators: estimator names to use; ``None`` uses every valid estimate given.
        window: poses kept in the fixed-lag smoother (≥ 3).
        robust_kernel: ``"cauchy"``, ``"huber"`` or ``"none"``.
        robust_k: the kernel's threshold in standard deviations; ``None`` for the
            kernel's usual constant (Cauchy 2.3849, Huber 1.345).
        smoothness: add the constant-velocity smoothness factors.
        accel_noise: ``(σ_ax, σ_ay, σ_α)`` of the smoothness factor (m s^-3/2,
            m s^-3/2, rad s^-3/2).
        iterations: iSAM2 updates per step (≥ 1; more relinearise the robust factors).

    """

    option_label: ClassVar[str] = "pose-graph fuser option"

    estimators: tuple[str, ...] | None = None
    window: int = setting(10, at_least=3, integer=True)
    robust_kernel: str = setting("cauchy", choices=ROBUST_KERNELS)
    robust_k: float | None = setting(None, above=0, optional=True)
    smoothness: bool = True
    accel_noise: tuple[float, float, float] = (1.0, 0.5, 0.5)
    iterations: int = setting(3, at_least=1, integer=True)

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "estimators", estimator_names_option(self.estimators))
        object.__setattr__(
            self, "accel_noise", accel_noise_option(self.accel_noise, "pose-graph fuser")
        )


def _block_rotation(theta: float) -> NDArray[np.float64]:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def tangent_covariance(pose: NDArray[np.float64], cov: NDArray[np.float64]) -> NDArray[np.float64]:
    """Parameter covariance of ``(t_x, t_y, θ)`` → covariance of GTSAM's local ``ξ``.

    GTSAM perturbs on the right, ``p ⊕ ξ = p · Exp(ξ) ≈ (t + R(θ) ξ_ρ, θ + ξ_θ)``, so
    ``δp = G ξ`` with ``G = blockdiag(R(θ), 1)`` and ``Σ_ξ = Gᵀ Σ G``.
    """
    G = _block_rotation(float(pose[2]))
    return G.T @ cov @ G


def parameter_covariance(
    pose: NDArray[np.float64], cov: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Inverse of :func:`tangent_covariance`: ``Σ = G Σ_ξ Gᵀ``."""
    G = _block_rotation(float(pose[2]))
    return G @ cov @ G.T


def robust_noise(cov: NDArray[np.float64], kernel: str, k: float | None) -> gtsam.noiseModel.Base:
    """A Gaussian noise model of covariance ``cov``, wrapped in the named robust kernel."""
    gauss = gtsam.noiseModel.Gaussian.Covariance(np.ascontiguousarray(0.5 * (cov + cov.T)))
    if kernel == "none":
        return gauss
    thr = ROBUST_KERNELS[kernel] if k is None else k
    m = gtsam.noiseModel.mEstimator
    est = m.Cauchy.Create(thr) if kernel == "cauchy" else m.Huber.Create(thr)
    return gtsam.noiseModel.Robust.Create(est, gauss)


def smoothness_factor(
    keys: tuple[int, int, int], dt1: float, dt2: float, accel_noise: tuple[float, float, float]
) -> gtsam.CustomFactor:
    """The constant-velocity factor on three consecutive poses (module docstring).

    Error ``e = Log(D₂) / dt₂ − Log(D₁) / dt₁`` with ``D₁ = X_a⁻¹ X_b``, ``D₂ = X_b⁻¹ X_c``;
    Jacobians by the chain rule through GTSAM's ``between`` and ``Logmap`` Jacobians.
    """
    sigma2 = np.square(np.asarray(accel_noise)) * (dt1 + dt2) / 3.0
    noise = gtsam.noiseModel.Diagonal.Variances(sigma2)

    def error(this: gtsam.CustomFactor, values: gtsam.Values, jac: list | None) -> np.ndarray:
        ka, kb, kc = this.keys()
        a, b, c = values.atPose2(ka), values.atPose2(kb), values.atPose2(kc)
        if jac is None:
            d1, d2 = a.between(b), b.between(c)
            return gtsam.Pose2.Logmap(d2) / dt2 - gtsam.Pose2.Logmap(d1) / dt1
        h1a, h1b, h2b, h2c, l1, l2 = (np.zeros((3, 3), order="F") for _ in range(6))
        d1 = a.between(b, h1a, h1b)
        d2 = b.between(c, h2b, h2c)
        e = gtsam.Pose2.Logmap(d2, l2) / dt2 - gtsam.Pose2.Logmap(d1, l1) / dt1
        jac[0] = -(l1 @ h1a) / dt1
        jac[1] = (l2 @ h2b) / dt2 - (l1 @ h1b) / dt1
        jac[2] = (l2 @ h2c) / dt2
        return e

    return gtsam.CustomFactor(noise, gtsam.KeyVector(list(keys)), error)


def twist_factor(
    keys: tuple[int, int], twist: NDArray[np.float64], observed: NDArray[np.bool_], noise
) -> gtsam.CustomFactor:
    """Factor on two consecutive poses: ``Log(X_a⁻¹ X_b)`` minus a measured twist (module doc).

    Args:
        keys: ``(X_a, X_b)``.
        twist: ``(3,)`` measured ``(ρ_x, ρ_y, θ)`` (m, m, rad) over the step.
        observed: ``(3,)`` which components are measured (the error keeps those rows).
        noise: noise model of the observed components.
    """
    rows = np.flatnonzero(observed)
    target = np.asarray(twist, dtype=np.float64)[rows]

    def error(this: gtsam.CustomFactor, values: gtsam.Values, jac: list | None) -> np.ndarray:
        ka, kb = this.keys()
        a, b = values.atPose2(ka), values.atPose2(kb)
        if jac is None:
            return gtsam.Pose2.Logmap(a.between(b))[rows] - target
        ha, hb, lj = (np.zeros((3, 3), order="F") for _ in range(3))
        d = a.between(b, ha, hb)
        e = gtsam.Pose2.Logmap(d, lj)[rows] - target
        jac[0] = (lj @ ha)[rows]
        jac[1] = (lj @ hb)[rows]
        return e

    return gtsam.CustomFactor(noise, gtsam.KeyVector(list(keys)), error)


def robust_weight(whitened_residual: float, kernel: str, k: float | None) -> float:
    """The weight the robust kernel gives a factor at a whitened residual (1 = full).

    Cauchy ``1 / (1 + (r / k)²)``, Huber ``min(1, k / r)``, none 1.
    """
    if kernel == "none":
        return 1.0
    thr = ROBUST_KERNELS[kernel] if k is None else k
    r = abs(float(whitened_residual))
    if kernel == "cauchy":
        return 1.0 / (1.0 + (r / thr) ** 2)
    return 1.0 if r <= thr else thr / r


def _pose(p: gtsam.Pose2) -> NDArray[np.float64]:
    return np.array([p.x(), p.y(), p.theta()])


def _positive_definite(cov: NDArray[np.float64]) -> NDArray[np.float64]:
    """Symmetrise and lift eigenvalues lost to round-off (huge unobserved variances)."""
    c = 0.5 * (cov + cov.T)
    w, v = np.linalg.eigh(c)
    floor = max(float(w.max()), 1.0) * 1e-14
    if w.min() > floor:
        return c
    return (v * np.maximum(w, floor)) @ v.T


@register_fuser("pose-graph")
class PoseGraphFuser(ConfiguredFuser[PoseGraphConfig]):
    """A robust sliding-window pose graph solved with iSAM2 (see the module docstring).

    Args:
        config: a :class:`PoseGraphConfig`; its fields may also be given as keywords.

    """

    name = "pose-graph"
    config_class = PoseGraphConfig

    def reset(self) -> None:
        """Forget the graph; the next update starts a new one at the identity."""
        params = gtsam.ISAM2Params()
        params.relinearizeSkip = 1
        params.setRelinearizeThreshold(1e-6)
        params.findUnusedFactorSlots = True  # reuse slots of marginalised factors
        # QR, not Cholesky: stretches driven on Doppler alone (θ weak for many steps)
        # make Cholesky report an indeterminate system.
        params.setFactorization("QR")
        # Propagate every change of the solution (the default stops below 1e-3).
        gauss_newton = gtsam.ISAM2GaussNewtonParams()
        gauss_newton.setWildfireThreshold(0.0)
        params.setOptimizationParams(gauss_newton)
        self._smoother = gtsam.IncrementalFixedLagSmoother(float(self.config.window - 1), params)
        self._k = 0
        self._last_rel: NDArray[np.float64] | None = None
        self._last_dt = 0.0
        self._ever_observed = np.zeros(3, dtype=bool)

    @property
    def poses(self) -> NDArray[np.float64]:
        """``(n, 3)`` smoothed poses of the scans still in the window, oldest first."""
        est = self._smoother.calculateEstimate()
        keys = [X(i) for i in range(self._k + 1) if est.exists(X(i))]
        return np.array([_pose(est.atPose2(k)) for k in keys]).reshape(-1, 3)

    def update(self, estimates: Mapping[str, Estimate], dt: float) -> Estimate:
        """Add scan ``k`` with one factor per usable estimate, solve, return ``X_{k-1}⁻¹ X_k``."""
        check_dt(dt, f"fuser {self.name!r}")  # the one time-order rule (core/order.py)
        cfg = self.config
        usable = usable_estimates(estimates, cfg.estimators)
        graph = gtsam.NonlinearFactorGraph()
        values = gtsam.Values()
        stamps: dict[int, float] = {}
        k = self._k + 1
        if k == 1:
            graph.add(
                gtsam.PriorFactorPose2(
                    X(0), gtsam.Pose2(), gtsam.noiseModel.Isotropic.Sigma(3, _ANCHOR_SIGMA)
                )
            )
            values.insert(X(0), gtsam.Pose2())
            stamps[X(0)] = 0.0
            previous = gtsam.Pose2()
        else:
            previous = self._smoother.calculateEstimate().atPose2(X(k - 1))

        guess = self._initial_guess(usable, dt)
        values.insert(X(k), previous.compose(gtsam.Pose2(*guess)))
        stamps[X(k)] = float(k)
        observed = np.zeros(3, dtype=bool)
        for e in usable.values():
            obs = observed_mask(e.cov)
            observed |= obs
            if is_twist(e):
                sub = e.cov[np.ix_(obs, obs)]
                noise = robust_noise(sub, cfg.robust_kernel, cfg.robust_k)
                graph.add(twist_factor((X(k - 1), X(k)), e.mean, obs, noise))
                continue
            weak = np.diag(np.where(obs, 0.0, WEAK_VARIANCE))
            cov = np.where(np.outer(obs, obs), e.cov, 0.0) + weak
            noise = robust_noise(tangent_covariance(e.mean, cov), cfg.robust_kernel, cfg.robust_k)
            graph.add(gtsam.BetweenFactorPose2(X(k - 1), X(k), gtsam.Pose2(*e.mean), noise))
        if not usable:
            coast = gtsam.noiseModel.Isotropic.Variance(3, WEAK_VARIANCE)
            graph.add(gtsam.BetweenFactorPose2(X(k - 1), X(k), gtsam.Pose2(*guess), coast))
        if cfg.smoothness and k >= 2:
            graph.add(
                smoothness_factor((X(k - 2), X(k - 1), X(k)), self._last_dt, dt, cfg.accel_noise)
            )

        self._smoother.update(graph, values, stamps)
        for _ in range(cfg.iterations - 1):
            self._smoother.update()
        self._k = k

        est = self._smoother.calculateEstimate()
        a, b = est.atPose2(X(k - 1)), est.atPose2(X(k))
        h1, h2 = np.zeros((3, 3), order="F"), np.zeros((3, 3), order="F")
        rel = a.between(b, h1, h2)
        joint = (
            self._smoother.getISAM2()
            .jointMarginalCovariance(gtsam.KeyVector([X(k - 1), X(k)]))
            .fullMatrix()
        )
        H = np.hstack([h1, h2])
        mean = _pose(rel)
        cov = _positive_definite(parameter_covariance(mean, H @ joint @ H.T))
        self._last_rel, self._last_dt = mean, dt
        self._ever_observed |= observed
        known = self._ever_observed if cfg.smoothness else observed
        for j in np.flatnonzero(~known):
            cov[j, :] = cov[:, j] = 0.0
            cov[j, j] = UNOBSERVED_VARIANCE
        if not usable:
            return invalid_estimate(self.name, "no valid estimate to fuse (graph coasted)")
        info: dict[str, object] = {
            "used": ",".join(usable),
            "window": float(min(k + 1, cfg.window)),
        }
        for name, e in usable.items():
            # Whitened residual of each estimate at the solution: large = down-weighted.
            obs = observed_mask(e.cov)
            if is_twist(e):
                r = (gtsam.Pose2.Logmap(rel) - np.asarray(e.mean))[obs]
                sigma = e.cov[np.ix_(obs, obs)]
            else:
                r = gtsam.Pose2.Logmap(gtsam.Pose2(*e.mean).between(rel))[obs]
                sigma = tangent_covariance(e.mean, e.cov)[np.ix_(obs, obs)]
            res = float(np.sqrt(r @ np.linalg.solve(sigma, r)))
            info[f"residual_{name}"] = res
            info[f"weight_{name}"] = robust_weight(res, cfg.robust_kernel, cfg.robust_k)
        return Estimate(mean=mean, cov=cov, name=self.name, info=info)

    def _initial_guess(self, usable: Mapping[str, Estimate], dt: float) -> NDArray[np.float64]:
        """Constant-velocity prediction; the sharpest estimate when there is no history."""
        if self._last_rel is not None:
            return exp(log(self._last_rel) * (dt / self._last_dt))
        if usable:
            best = min(usable.values(), key=lambda e: float(np.linalg.det(e.cov[:2, :2])))
            return np.asarray(best.mean, dtype=np.float64)
        return np.zeros(3)
