"""Kalman and pose graph on a constant-curvature arc: Doppler is a velocity, not a chord.

Closed form: at speed v and yaw rate ω for dt, the relative pose is the arc
(R sin θ, R (1 − cos θ), θ) with R = v / ω, θ = ω dt. Doppler measures the twist
(v dt, 0); reading it as the chord would put the lateral motion at 0 instead of
R (1 − cos θ) = 6.2 cm per frame at 10 m/s and 0.2 rad/s.
"""

import numpy as np
import pytest

from fusionodom import create_fuser
from fusionodom.core import Estimate
from fusionodom.core.estimate import UNOBSERVED_VARIANCE

V, OMEGA, DT = 10.0, 0.2, 0.25
R, THETA = V / OMEGA, OMEGA * DT
ARC = np.array([R * np.sin(THETA), R * (1.0 - np.cos(THETA)), THETA])
SM_SIGMA = np.array([0.1, 0.1, 0.002])  # a noisy scan matcher, good heading
D_SIGMA = 0.01  # a sharp Doppler translation


def steps(n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        sm = Estimate(
            mean=ARC + rng.normal(0.0, SM_SIGMA), cov=np.diag(SM_SIGMA**2), name="correlative"
        )
        rho = np.array([V * DT, 0.0]) + rng.normal(0.0, D_SIGMA, 2)
        dop = Estimate(
            mean=[rho[0], rho[1], 0.0],
            cov=np.diag([D_SIGMA**2, D_SIGMA**2, UNOBSERVED_VARIANCE]),
            name="doppler",
            info={"translation": "twist"},
        )
        yield {"correlative": sm, "doppler": dop}


def test_the_closed_form_arc_is_the_se2_exponential():
    from fusionodom.geometry import exp

    np.testing.assert_allclose(exp([V * DT, 0.0, THETA]), ARC, atol=1e-14)
    assert ARC[1] == pytest.approx(0.0625, abs=2e-4)


@pytest.mark.parametrize("name", ["kalman", "pose-graph"])
def test_fused_lateral_motion_is_unbiased_in_a_turn(name):
    f = create_fuser(name)
    out = np.array([f.update(s, DT).mean for s in steps(120)])[20:]  # past the start-up
    err = out - ARC
    # Unbiased: the mean lateral error is within 3 standard errors of zero, far below
    # the 6 cm of the chord reading; and at least as good per frame as the matcher alone.
    sem = err[:, 1].std() / np.sqrt(len(err))
    assert abs(err[:, 1].mean()) < max(3 * sem, 2e-3)
    assert np.sqrt(np.mean(err[:, 1] ** 2)) < SM_SIGMA[1]
    # Forward motion follows the (sharper) Doppler: the chord's t_x, not ρ_x.
    assert abs(err[:, 0].mean()) < 3e-3
