"""Post-training calibration of DAVE-NN's distributions, fitted on validation logs.

An estimator's covariance is a promise the fusers rely on (issue 9, item 4). DAVE-NN is
trained with L1 on the soft-argmax *mean* of its bins only (paper, Sec. IV-B), so
nothing in training shapes the spread of its bin distributions: after the ``cpu``
training they are either nearly flat (σ ≈ 1.7 m on t_x, the uniform's 6 m / √12) where
the mean is good, or a spike one bin wide (σ ≈ 0.014 m) where the frames that fail are
(``docs/estimators.md``, learned section). Two things are fitted per axis
(``tx``, ``ty``, ``theta``) on the validation logs of the training split, after
training, and stored in the checkpoint (``calibration``):

- **temperature** ``T`` (Guo et al. 2017): the bin distribution becomes
  ``softmax(logits / T)``, ``T`` minimising the validation negative log-likelihood of
  the ground truth under it (the density between two bin centres interpolated
  linearly). It applies to the log-probability grids the estimate publishes
  (``grids["tx"]`` …). The mean stays the network's trained soft-argmax at ``T = 1``:
  the tempered mean is another regression output that training never fitted (on the
  validation logs of the ``cpu`` models it had 1.8–2.3× the RMS error).
- **variance model** ``σ² = var_scale · v + var_floor`` with ``v`` the spread of the
  network's own distribution (the variance it reported uncalibrated, bin²/12 included):
  ``var_scale`` and ``var_floor`` minimise the Gaussian NLL of the validation errors
  about the reported mean. It nests a pure scale (``var_floor = 0``) and a constant
  σ (``var_scale = 0``); the fit picks, the data decide.

A checkpoint without ``calibration`` (written before it existed) loads with the
identity (``T = 1``, ``var_scale = 1``, ``var_floor = 0``: the raw distribution) and a
``WARNING:`` line.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize, minimize_scalar
from scipy.special import logsumexp

from fusionodom.core.grids import grid_moments
from fusionodom.errors import CheckedSettings, ConfigError, setting

__all__ = [
    "AXES",
    "AxisCalibration",
    "DaveCalibration",
    "calibration_stats",
    "fit_dave_calibration",
    "fit_temperature",
    "fit_variance",
    "target_nll",
]

#: DAVE-NN's heads, in output order.
AXES = ("tx", "ty", "theta")
#: Bounds of the fitted temperature (a flat distribution is reached well inside).
TEMPERATURE_BOUNDS = (1e-2, 1e3)
#: Smallest variance floor the fit may return (unit²; keeps σ² > 0 for a spike).
MIN_FLOOR = 1e-12


@dataclass(frozen=True)
class AxisCalibration(CheckedSettings):
    """The calibration of one head.

    Attributes:
        temperature: ``T`` of the published distribution ``softmax(logits / T)``.
        var_scale: factor on the network's own variance.
        var_floor: variance added (unit², m² or rad²).
    """

    option_label: ClassVar[str] = "calibration"

    temperature: float = setting(1.0, above=0)
    var_scale: float = setting(1.0, at_least=0)
    var_floor: float = setting(0.0, at_least=0)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.var_scale == 0 and self.var_floor == 0:
            raise ConfigError("calibration var_scale and var_floor cannot both be 0")

    def variance(self, spread: ArrayLike) -> NDArray[np.float64] | float:
        """The calibrated variance for the network's own variance ``spread``."""
        out = self.var_scale * np.asarray(spread, dtype=np.float64) + self.var_floor
        return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class DaveCalibration:
    """DAVE-NN's calibration: one :class:`AxisCalibration` per head, and what it did.

    Attributes:
        axes: per head name (``tx``, ``ty``, ``theta``).
        method: ``"validation"`` (fitted after training) or ``"identity"`` (none).
        report: the fit's record: ``fitted_on`` (validation logs), ``samples``, and per
            head ``before`` / ``after`` statistics (:func:`calibration_stats`).
    """

    axes: Mapping[str, AxisCalibration] = field(
        default_factory=lambda: {a: AxisCalibration() for a in AXES}
    )
    method: str = "identity"
    report: Mapping[str, Any] = field(default_factory=dict)

    @property
    def calibrated(self) -> bool:
        """Whether it was fitted (not the identity of an old checkpoint)."""
        return self.method != "identity"

    def axis(self, i: int) -> AxisCalibration:
        """The calibration of head ``i`` (in :data:`AXES` order)."""
        return self.axes[AXES[i]]

    def describe(self) -> str:
        """One line: the fitted parameters (``σ_floor`` in the head's unit)."""
        if not self.calibrated:
            return "none (uncalibrated checkpoint: the network's raw distribution)"
        parts = [
            f"{a}: T {c.temperature:.3g}, var_scale {c.var_scale:.3g}, "
            f"σ_floor {math.sqrt(c.var_floor):.3g}"
            for a, c in self.axes.items()
        ]
        return f"{self.method} ({'; '.join(parts)})"

    def to_plain(self) -> dict[str, Any]:
        """Plain data for a checkpoint (``weights_only`` loadable) or JSON."""
        return {
            "method": self.method,
            "axes": {
                a: {"temperature": c.temperature, "var_scale": c.var_scale,
                    "var_floor": c.var_floor}
                for a, c in self.axes.items()
            },
            "report": dict(self.report),
        }

    @classmethod
    def from_plain(cls, data: Mapping[str, Any], where: str = "checkpoint") -> DaveCalibration:
        """The calibration stored by :meth:`to_plain`.

        Raises:
            ConfigError: heads missing or parameters out of range.
        """
        try:
            axes = {a: AxisCalibration(**{k: float(v) for k, v in data["axes"][a].items()})
                    for a in AXES}
            return cls(axes=axes, method=str(data["method"]), report=dict(data.get("report", {})))
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: the stored calibration is not readable ({exc})") from exc


def _interp_index(support: NDArray[np.float64], target: NDArray[np.float64]):
    step = float(support[1] - support[0])
    pos = np.clip((target - support[0]) / step, 0.0, support.size - 1 - 1e-9)
    i = np.floor(pos).astype(np.int64)
    return i, pos - i, step


def target_nll(
    logits: ArrayLike, support: ArrayLike, target: ArrayLike, temperature: float = 1.0
) -> float:
    """Mean negative log-density of ``target`` under ``softmax(logits / T)`` over ``support``.

    The density between two bin centres is the linear interpolation of their
    probabilities divided by the bin spacing (a target beyond the support is read at
    its end bin). ``logits`` is ``(N, B)``, ``support`` ``(B,)`` evenly spaced,
    ``target`` ``(N,)``.
    """
    z = np.asarray(logits, dtype=np.float64) / float(temperature)
    s = np.asarray(support, dtype=np.float64)
    y = np.asarray(target, dtype=np.float64)
    lp = z - logsumexp(z, axis=-1, keepdims=True)
    i, f, step = _interp_index(s, y)
    rows = np.arange(y.size)
    p = (1.0 - f) * np.exp(lp[rows, i]) + f * np.exp(lp[rows, i + 1])
    return float(-np.mean(np.log(np.maximum(p, 1e-300) / step)))


def fit_temperature(logits: ArrayLike, support: ArrayLike, target: ArrayLike) -> float:
    """The ``T`` minimising :func:`target_nll` (Guo et al. 2017).

    Searched in log T within :data:`TEMPERATURE_BOUNDS`.
    """
    lo, hi = (math.log(b) for b in TEMPERATURE_BOUNDS)
    res = minimize_scalar(
        lambda lt: target_nll(logits, support, target, math.exp(lt)),
        bounds=(lo, hi), method="bounded", options={"xatol": 1e-5},
    )
    return float(math.exp(res.x))


def _gauss_nll(var: NDArray[np.float64], err2: NDArray[np.float64]) -> float:
    return float(np.mean(0.5 * np.log(2.0 * np.pi * var) + 0.5 * err2 / var))


def fit_variance(spread: ArrayLike, err2: ArrayLike) -> tuple[float, float]:
    """``(var_scale, var_floor)`` minimising the Gaussian NLL of the errors² ``err2``.

    The model is ``σ² = var_scale · spread + var_floor`` (both ≥ 0). Started from the
    better of the two closed forms, the scale alone (``mean(err² / spread)``) and the
    floor alone (``mean(err²)``), then refined jointly (L-BFGS-B, analytic gradient).
    """
    v = np.asarray(spread, dtype=np.float64)
    e2 = np.asarray(err2, dtype=np.float64)
    if v.size == 0 or v.shape != e2.shape or np.any(v <= 0):
        raise ConfigError("fit_variance needs matching, non-empty arrays with spread > 0")
    starts = [(float(np.mean(e2 / v)), MIN_FLOOR), (0.0, max(float(np.mean(e2)), MIN_FLOOR))]
    x0 = min(starts, key=lambda ab: _gauss_nll(ab[0] * v + ab[1], e2))
    # Scaled parameters (a·v̄, b) so both are of the size of the errors².
    vbar = float(np.mean(v))

    def fun(q: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        a, b = q[0] / vbar, q[1]
        var = a * v + b
        g = 0.5 * (1.0 / var - e2 / var**2)
        return _gauss_nll(var, e2), np.array([np.mean(g * v) / vbar, np.mean(g)])

    res = minimize(fun, [x0[0] * vbar, x0[1]], jac=True, method="L-BFGS-B",
                   bounds=[(0.0, None), (MIN_FLOOR, None)])
    a, b = float(res.x[0]) / vbar, float(res.x[1])
    if _gauss_nll(a * v + b, e2) > _gauss_nll(x0[0] * v + x0[1], e2):
        a, b = x0  # the refinement never makes it worse
    return a, b


def calibration_stats(mean: ArrayLike, var: ArrayLike, target: ArrayLike) -> dict[str, float]:
    """How well ``N(mean, var)`` describes ``target``.

    Returns ``nees`` (mean (err/σ)², 1 calibrated, > 1 over-confident), ``in_2sigma``
    (0.95 for a calibrated Gaussian), ``max_abs_z`` (largest |err|/σ), ``nll``
    (Gaussian), ``rms`` (error), ``median_sigma`` and ``samples``.
    """
    m, v, y = (np.asarray(a, dtype=np.float64) for a in (mean, var, target))
    e2 = (y - m) ** 2
    z2 = e2 / v
    return {
        "nees": float(np.mean(z2)),
        "in_2sigma": float(np.mean(z2 <= 4.0)),
        "max_abs_z": float(np.sqrt(np.max(z2))),
        "nll": _gauss_nll(v, e2),
        "rms": float(np.sqrt(np.mean(e2))),
        "median_sigma": float(np.median(np.sqrt(v))),
        "samples": int(y.size),
    }


def network_moments(logits: ArrayLike, support: ArrayLike) -> tuple[NDArray, NDArray]:
    """``(N,)`` means and variances of ``softmax(logits)`` per row.

    At T = 1, bin²/12 included: what the uncalibrated estimator reports.
    """
    rows = [grid_moments(support, row) for row in np.asarray(logits, dtype=np.float64)]
    return np.array([m for m, _ in rows]), np.array([v for _, v in rows])


def fit_dave_calibration(
    logits: ArrayLike,
    supports: ArrayLike,
    targets: ArrayLike,
    fitted_on: Sequence[str] = (),
) -> DaveCalibration:
    """Fit the calibration of every head on validation samples.

    Args:
        logits: ``(N, 3, B)`` network outputs on the validation scans.
        supports: ``(3, B)`` bin centres of the heads.
        targets: ``(N, 3)`` ground truth (each scan's own-sweep motion).
        fitted_on: the validation logs (recorded).

    Raises:
        ConfigError: shapes that do not match, or fewer than 2 samples.
    """
    lg = np.asarray(logits, dtype=np.float64)
    sp = np.asarray(supports, dtype=np.float64)
    y = np.asarray(targets, dtype=np.float64)
    if lg.ndim != 3 or lg.shape[1] != len(AXES) or sp.shape != lg.shape[1:] or \
            y.shape != lg.shape[:2] or lg.shape[0] < 2:
        raise ConfigError(
            f"calibration needs (N, 3, B) logits, (3, B) supports and (N, 3) targets with "
            f"N >= 2; got {lg.shape}, {sp.shape}, {y.shape}"
        )
    axes, report = {}, {"fitted_on": [str(p) for p in fitted_on], "samples": int(lg.shape[0])}
    for i, name in enumerate(AXES):
        mean, spread = network_moments(lg[:, i], sp[i])
        temperature = fit_temperature(lg[:, i], sp[i], y[:, i])
        scale, floor = fit_variance(spread, (y[:, i] - mean) ** 2)
        cal = AxisCalibration(temperature=temperature, var_scale=scale, var_floor=floor)
        axes[name] = cal
        report[name] = {
            "before": calibration_stats(mean, spread, y[:, i]),
            "after": calibration_stats(mean, cal.variance(spread), y[:, i]),
            "target_nll_before": target_nll(lg[:, i], sp[i], y[:, i]),
            "target_nll_after": target_nll(lg[:, i], sp[i], y[:, i], temperature),
        }
    return DaveCalibration(axes=axes, method="validation", report=report)
