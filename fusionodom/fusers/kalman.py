"""``kalman``: a constant-velocity Kalman filter on the body twist (filterpy).

State ``x = (v_x, v_y, ω)`` (m/s, m/s, rad/s) in the body frame, ``F = I`` (constant
velocity) and process noise ``Q = diag(σ_ax², σ_ay², σ_α²) · dt``: white acceleration
with spectral densities ``σ²`` makes the velocity a random walk. The initial state is
zero with covariance ``UNOBSERVED_VARIANCE · I`` (no information).

Each valid estimate is a measurement of the twist. A relative pose ``p`` (a chord:
scan matching) becomes ``z = log(p) / dt`` (exact SE(2) log). An estimate whose
translation is already a twist ``ρ = v · dt`` (``info["translation"] == "twist"``: the
Doppler velocity, :func:`~fusionodom.fusers.selection.is_twist`) is a direct linear
measurement of the velocity, ``z = (ρ, θ) / dt`` and ``R = Σ / dt²``: taking ``log`` of
it with the predicted θ would rotate a straight displacement that is not a chord and
bias the lateral velocity by ``−ω ρ_x / 2`` (0.25 m/s at 10 m/s and 0.2 rad/s).
A chord's covariance is propagated to first order,
``R = J_log Σ Jᵀ_log / dt²`` (``measurement_jacobian="first-order"``, default) or
simply ``R = Σ / dt²`` (``"dt-scaling"``). Components the estimator cannot observe
(variance ≥ ``UNOBSERVED_VARIANCE / 10``, e.g. θ from Doppler) are not measured: they
are taken from the filter's prediction for the log map and the measurement keeps only
the observed rows (``H`` selects them), so they add no information.

Two estimates that observe a component in common are first tested against each
other, without the filter: ``Δᵀ (R_a + R_b)⁻¹ Δ > χ²_m(gate_probability)`` on the ``m``
shared components (:func:`disagreement`) means they cannot both be right, and one of
the pair, its *loser*, is set aside. Where the filter predicts those components, the
prediction decides: the one with the smaller chi-square tail probability of its
innovation loses (what applying the most consistent first and gating the next used to
decide). Where it does not (the uninformative state at the start and after a
re-initialisation), the broader one along the disagreement loses, the one whose own
error scale puts the other's value nearer (``Δᵀ R⁻¹ Δ`` smaller), as a robust kernel
on both residuals (the ``pose-graph`` fuser's Cauchy) settles on the tighter one.
Without that second rule the first estimate applied to the uninformative state decided
it, whichever it was (the order by NIS against a 10⁶ prior variance is arbitrary), and
the gate against the prediction kept it so: in the tunnel, a scan matcher stuck near
zero motion, with Doppler rejected in every frame (``docs/results.md``). A loser still
measures the components its winner does not observe (the matcher's θ against Doppler),
through the marginal of those rows, gated like any measurement.

The others are applied one after another (filterpy's ``update`` with per-call ``H``,
``R``), most consistent first (smallest normalised innovation squared against the
prediction); each is gated before its update: it is rejected when
``yᵀ S⁻¹ y > χ²_m(gate_probability)`` with ``m`` observed components, innovation ``y``
and ``S = H P Hᵀ + R`` against the current state. If, ``max_rejected_steps`` steps in a
row, some state component observed by a valid estimate was observed by no accepted one
(every estimate rejected; or Doppler, blind to θ, accepted while the scan matcher, the
only θ sensor, is rejected), the filter assumes it has lost track, resets its
covariance to the uninformative prior and assimilates that step's estimates afresh
(conflicts then decided by the covariances, as at the start).

The output is the relative pose ``exp(x dt)`` with covariance
``J_exp (P dt²) J_expᵀ``; a state component never measured since :meth:`reset` is
reported with variance ``UNOBSERVED_VARIANCE`` (and no correlation), so the pipeline
fills it from its motion prior.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from itertools import combinations
from typing import ClassVar

import numpy as np
from filterpy.kalman import KalmanFilter
from numpy.typing import NDArray
from scipy.stats import chi2

from fusionodom.core import Estimate, invalid_estimate
from fusionodom.core.estimate import UNOBSERVED_THRESHOLD, UNOBSERVED_VARIANCE
from fusionodom.core.order import check_dt
from fusionodom.errors import CheckedSettings, setting
from fusionodom.fusers.configured import (
    ConfiguredFuser,
    accel_noise_option,
    estimator_names_option,
)
from fusionodom.fusers.selection import is_twist, observed_mask, usable_estimates
from fusionodom.geometry import exp, exp_jacobian, log, log_jacobian
from fusionodom.registry import register_fuser

__all__ = [
    "Disagreement",
    "KalmanConfig",
    "KalmanFuser",
    "MEASUREMENT_JACOBIANS",
    "TwistMeasurement",
    "disagreement",
    "twist_measurement",
]

#: How an estimate's pose covariance becomes a twist covariance.
MEASUREMENT_JACOBIANS = ("first-order", "dt-scaling")


@dataclass(frozen=True, kw_only=True)
class KalmanConfig(CheckedSettings):
    """Options of the ``kalman`` fuser.

    Attributes:
        estimators: estimator names to use; ``None`` uses every valid estimate given.
        accel_noise: ``(σ_ax, σ_ay, σ_α)``, the spectral densities' square roots of the
            white acceleration (m s^-3/2, m s^-3/2, rad s^-3/2): ``Q = diag(σ²) dt``.
            σ_α = 2 (was 0.5): with the scan matcher's sub-pixel covariance, 0.5 gated
            the matcher out in campus turns; on a training log (mixed, seed 11) 2 gave
            1.89 % / 11.4 °/km against 4.66 % / 19.6 °/km (``docs/results.md``).
        gate_probability: chi-square gate probability (e.g. 0.99 rejects innovations
            beyond the 99th percentile), of the gate against the prediction and of the
            test between two estimates; ``None`` disables both (every estimate is
            applied: a plain Kalman filter).
        measurement_jacobian: ``"first-order"`` or ``"dt-scaling"`` (module docstring).
        max_rejected_steps: after this many consecutive steps with a state component
            whose every observing estimate was gated out, the filter re-initialises
            (module docstring).

    """

    option_label: ClassVar[str] = "kalman fuser option"

    estimators: tuple[str, ...] | None = None
    accel_noise: tuple[float, float, float] = (1.0, 0.5, 2.0)
    gate_probability: float | None = setting(0.99, above=0, below=1, optional=True)
    measurement_jacobian: str = setting("first-order", choices=MEASUREMENT_JACOBIANS)
    max_rejected_steps: int = setting(4, above=0, integer=True)

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "estimators", estimator_names_option(self.estimators))
        object.__setattr__(
            self, "accel_noise", accel_noise_option(self.accel_noise, "kalman fuser")
        )


@dataclass(frozen=True, kw_only=True)
class TwistMeasurement:
    """One estimate as a linear measurement of the twist state.

    Attributes:
        z: ``(m, 1)`` measured twist components (m/s, m/s, rad/s).
        H: ``(m, 3)`` rows of the identity selecting the observed components.
        R: ``(m, m)`` measurement covariance.
        observed: ``(3,)`` which of ``(v_x, v_y, ω)`` are measured.

    """

    z: NDArray[np.float64]
    H: NDArray[np.float64]
    R: NDArray[np.float64]
    observed: NDArray[np.bool_]


def twist_measurement(
    estimate: Estimate, predicted_pose: NDArray[np.float64], dt: float, jacobian: str
) -> TwistMeasurement:
    """Turn a relative-pose estimate into a twist measurement (module docstring).

    Args:
        estimate: a valid estimate of the relative pose over ``dt``.
        predicted_pose: the filter's predicted relative pose, which stands in for the
            components the estimate does not observe.
        dt: seconds between the two scans.
        jacobian: ``"first-order"`` or ``"dt-scaling"``.

    """
    obs = observed_mask(estimate.cov)
    if is_twist(estimate):
        # A velocity times dt: measured directly, no log map (module docstring).
        H = np.eye(3)[obs]
        R = estimate.cov[np.ix_(obs, obs)] / dt**2
        z = estimate.mean[obs] / dt
        return TwistMeasurement(z=z.reshape(-1, 1), H=H, R=0.5 * (R + R.T), observed=obs)
    pose = np.where(obs, estimate.mean, predicted_pose)
    cov = np.where(np.outer(obs, obs), estimate.cov, 0.0)
    if jacobian == "first-order":
        J = log_jacobian(pose)[:, obs]
        r_full = J @ cov[np.ix_(obs, obs)] @ J.T / dt**2
    else:
        r_full = cov / dt**2
    z_full = log(pose) / dt
    H = np.eye(3)[obs]
    R = r_full[np.ix_(obs, obs)]
    return TwistMeasurement(z=z_full[obs].reshape(-1, 1), H=H, R=0.5 * (R + R.T), observed=obs)


@dataclass(frozen=True, kw_only=True)
class Disagreement:
    """How two twist measurements ``a``, ``b`` differ on the components both observe.

    With ``Δ = z_a − z_b`` on those components (m/s, m/s, rad/s):

    Attributes:
        nis: ``Δᵀ (R_a + R_b)⁻¹ Δ``; chi-square with ``dof`` degrees of freedom when
            both are right within their covariances.
        dof: how many components both observe.
        surprise_a: ``Δᵀ R_a⁻¹ Δ``: how far ``b``'s value lies in ``a``'s own error
            scale (large: ``a`` claims to exclude ``b``'s value).
        surprise_b: ``Δᵀ R_b⁻¹ Δ``, the same for ``b``.

    """

    nis: float
    dof: int
    surprise_a: float
    surprise_b: float


def disagreement(a: TwistMeasurement, b: TwistMeasurement) -> Disagreement | None:
    """Compare two measurements on their shared components; ``None`` if they share none."""
    shared = a.observed & b.observed
    if not shared.any():
        return None
    ia = np.flatnonzero(shared[a.observed])  # rows of a (and b) for the shared components
    ib = np.flatnonzero(shared[b.observed])
    d = a.z[ia, 0] - b.z[ib, 0]
    ra = a.R[np.ix_(ia, ia)]  # the marginal covariance of the shared rows
    rb = b.R[np.ix_(ib, ib)]
    return Disagreement(
        nis=float(d @ np.linalg.solve(ra + rb, d)),
        dof=int(shared.sum()),
        surprise_a=float(d @ np.linalg.solve(ra, d)),
        surprise_b=float(d @ np.linalg.solve(rb, d)),
    )


def _unshared_part(m: TwistMeasurement, other: TwistMeasurement) -> TwistMeasurement | None:
    """The rows of ``m`` for the components ``other`` does not observe (its marginal)."""
    own = m.observed & ~other.observed
    if not own.any():
        return None
    rows = np.flatnonzero(own[m.observed])
    return TwistMeasurement(
        z=m.z[rows], H=m.H[rows], R=m.R[np.ix_(rows, rows)], observed=own
    )


@dataclass(frozen=True, kw_only=True)
class _Step:
    """What one pass of :meth:`KalmanFuser._assimilate` did."""

    accepted: tuple[str, ...]
    losers: dict[str, str]
    nis: dict[str, float]
    kept: NDArray[np.bool_]


@register_fuser("kalman")
class KalmanFuser(ConfiguredFuser[KalmanConfig]):
    """A constant-velocity Kalman filter with chi-square gating (see the module docstring).

    Args:
        config: a :class:`KalmanConfig`; its fields may also be given as keywords.

    """

    name = "kalman"
    config_class = KalmanConfig

    @property
    def state(self) -> NDArray[np.float64]:
        """``(3,)`` current twist estimate ``(v_x, v_y, ω)`` (m/s, m/s, rad/s)."""
        return self._kf.x[:, 0].copy()

    @property
    def state_cov(self) -> NDArray[np.float64]:
        """``(3, 3)`` its covariance."""
        return self._kf.P.copy()

    def reset(self) -> None:
        """Forget the state: zero twist with an uninformative covariance."""
        kf = KalmanFilter(dim_x=3, dim_z=3)
        kf.x = np.zeros((3, 1))
        kf.P = np.eye(3) * UNOBSERVED_VARIANCE
        kf.F = np.eye(3)
        kf.H = np.eye(3)
        self._kf = kf
        self._rejected_run = 0
        self._rejected_total = 0

    def update(self, estimates: Mapping[str, Estimate], dt: float) -> Estimate:
        """Predict over ``dt`` seconds, then update with each usable estimate (gated)."""
        check_dt(dt, f"fuser {self.name!r}")  # the one time-order rule (core/order.py)
        cfg = self.config
        kf = self._kf
        kf.predict(Q=np.diag(np.square(cfg.accel_noise)) * dt)
        usable = usable_estimates(estimates, cfg.estimators)
        if not usable:
            return invalid_estimate(self.name, "no valid estimate to fuse (filter coasted)")

        predicted_pose = exp(kf.x[:, 0] * dt)
        meas = {
            k: twist_measurement(e, predicted_pose, dt, cfg.measurement_jacobian)
            for k, e in usable.items()
        }
        meas = {k: m for k, m in meas.items() if m.observed.any()}
        step = self._assimilate(meas)
        reinitialised = False
        # A state component that some valid estimate observes but no accepted one does
        # (all estimates rejected; or Doppler accepted while the only θ-observing matcher
        # is rejected) is running on prediction alone against its own sensor.
        if self._lost(meas, step):
            self._rejected_run += 1
            if self._rejected_run >= cfg.max_rejected_steps:
                # Lost track (e.g. a real acceleration beyond the model): start afresh
                # from this step's estimates alone, conflicts resolved without a
                # prediction (by their covariances).
                kf.P = np.eye(3) * UNOBSERVED_VARIANCE
                step = self._assimilate(meas)
                reinitialised = True
                self._rejected_run = 0
        else:
            self._rejected_run = 0
        rejected = [k for k in meas if k not in step.accepted]
        self._rejected_total += len(rejected)
        info: dict[str, object] = {f"nis_{k}": v for k, v in step.nis.items()}
        for k in usable:
            info[f"gated_{k}"] = 1.0 if k in rejected else 0.0
        for k in meas:
            info[f"conflict_{k}"] = 1.0 if k in step.losers else 0.0
        info.update(
            {
                "accepted": ",".join(step.accepted),
                "rejected": float(len(rejected)),
                "rejected_total": float(self._rejected_total),
                "reinitialised": 1.0 if reinitialised else 0.0,
            }
        )
        mean, cov = self._relative_pose(dt)
        return Estimate(mean=mean, cov=cov, name=self.name, info=info)

    def _gate(self, dof: int) -> float:
        """The chi-square gate for ``dof`` components (``inf`` without gating)."""
        p = self.config.gate_probability
        return np.inf if p is None else float(chi2.ppf(p, dof))

    def _assimilate(self, meas: Mapping[str, TwistMeasurement]) -> _Step:
        """Resolve conflicts, then gate and apply the rest, most consistent first."""
        kf = self._kf
        nis0 = {k: self._nis(m) for k, m in meas.items()}
        losers = self._resolve_conflicts(meas, nis0)
        nis = {k: nis0[k] for k in losers}
        accepted: list[str] = []
        applied: list[NDArray[np.bool_]] = []
        # Most consistent first, so one outlier cannot drag the state before being tested.
        for k in sorted((k for k in meas if k not in losers), key=lambda k: (nis0[k], k)):
            m = meas[k]
            nis[k] = self._nis(m)
            if nis[k] > self._gate(m.H.shape[0]):
                continue
            kf.update(m.z, R=m.R, H=m.H)
            accepted.append(k)
            applied.append(m.observed)
        # A loser still measures what its winner cannot see (the matcher's θ against
        # Doppler), through the marginal of those rows, gated like any measurement.
        for k, winner in sorted(losers.items()):
            part = _unshared_part(meas[k], meas[winner])
            if part is None or self._nis(part) > self._gate(part.H.shape[0]):
                continue
            kf.update(part.z, R=part.R, H=part.H)
            applied.append(part.observed)
        kept = np.any(applied, axis=0) if applied else np.zeros(3, dtype=bool)
        return _Step(accepted=tuple(accepted), losers=dict(losers), nis=nis, kept=kept)

    def _resolve_conflicts(
        self, meas: Mapping[str, TwistMeasurement], nis: Mapping[str, float]
    ) -> dict[str, str]:
        """Which estimates lose a pairwise conflict, each mapped to the one it lost to."""
        if self.config.gate_probability is None:
            return {}
        pairs = []
        for a, b in combinations(sorted(meas), 2):
            d = disagreement(meas[a], meas[b])
            if d is not None and d.nis > self._gate(d.dof):
                pairs.append((d.nis, a, b, d))
        losers: dict[str, str] = {}
        # The sharpest conflict first; an estimate that already lost is out of the rest.
        for _, a, b, d in sorted(pairs, key=lambda t: -t[0]):
            if a in losers or b in losers:
                continue
            shared = meas[a].observed & meas[b].observed
            if np.all(np.diag(self._kf.P)[shared] < UNOBSERVED_THRESHOLD):
                # The prediction decides: the one it finds the less likely loses
                # (chi-square tail probabilities, as the two may differ in dof).
                tail_a = chi2.logsf(nis[a], meas[a].H.shape[0])
                tail_b = chi2.logsf(nis[b], meas[b].H.shape[0])
                loser = a if tail_a < tail_b else b
            else:
                # No prediction of these components (at the start, after a
                # re-initialisation): keep the estimate the other lies farther from in
                # its own error scale, i.e. set aside the broader one along the conflict.
                loser = a if d.surprise_a < d.surprise_b else b
            losers[loser] = b if loser == a else a
        return losers

    @staticmethod
    def _lost(meas: Mapping[str, TwistMeasurement], step: _Step) -> bool:
        """Whether a component some estimate observes was measured by none this step."""
        seen = np.any([m.observed for m in meas.values()], axis=0)
        return bool(np.any(seen & ~step.kept))

    def _nis(self, m: TwistMeasurement) -> float:
        """Normalised innovation squared ``yᵀ S⁻¹ y`` of ``m`` against the current state."""
        kf = self._kf
        y = m.z - m.H @ kf.x
        S = m.H @ kf.P @ m.H.T + m.R
        return float((y.T @ np.linalg.solve(S, y))[0, 0])

    def _relative_pose(self, dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``exp(x dt)`` and its first-order covariance; never-measured parts unobserved."""
        x = self._kf.x[:, 0]
        P = self._kf.P
        known = np.diag(P) < UNOBSERVED_THRESHOLD
        xi = np.where(known, x, 0.0) * dt
        J = exp_jacobian(xi)[:, known]
        cov = np.zeros((3, 3))
        cov += J @ (P[np.ix_(known, known)] * dt**2) @ J.T
        for j in np.flatnonzero(~known):
            cov[j, :] = cov[:, j] = 0.0
            cov[j, j] = UNOBSERVED_VARIANCE
        return exp(xi), 0.5 * (cov + cov.T)
