"""quadlab.studies.resonance: energy return and driven swings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadlab.sim.model import build_model, joint_table
from quadlab.studies import resonance


def test_energy_return():
    assert resonance.energy_return(0.0) == 1.0
    assert resonance.energy_return(1.0) == 0.0 and resonance.energy_return(2.0) == 0.0
    z = 0.3
    assert resonance.energy_return(z) == pytest.approx(math.exp(-2 * math.pi * z / math.sqrt(1 - z * z)))
    out = resonance.energy_return(np.array([0.1, 0.2]))
    assert out.shape == (2,) and out[0] > out[1]
    with pytest.raises(ValueError):
        resonance.energy_return(-0.1)


def test_linear_swing_cost_is_pi_c_omega_at_resonance_and_more_elsewhere():
    k, c, inertia = 200.0, 5.0, 0.4
    f_n = math.sqrt(k / inertia) / (2 * math.pi)
    assert resonance.linear_swing_cost(k, c, inertia, f_n) == pytest.approx(math.pi * c * 2 * math.pi * f_n)
    freqs = np.linspace(0.3 * f_n, 3 * f_n, 50)
    cost = resonance.linear_swing_cost(k, c, inertia, freqs)
    assert np.all(cost >= math.pi * c * 2 * math.pi * freqs - 1e-9)
    # without damping, positive work per cycle is |k - I w^2| q0^2 (push, then brake, each half)
    w = 2 * math.pi * 2 * f_n
    assert resonance.linear_swing_cost(k, 0.0, inertia, 2 * f_n) == pytest.approx(abs(k - inertia * w**2))


def test_driven_swing_near_resonance_matches_the_linear_joint():
    row = next(r for r in joint_table(build_model()) if r["joint"] == "lh_thigh")
    swing = resonance.driven_swing("lh_thigh", row["natural_frequency_hz"], ctrl=0.5)
    assert swing.torque == pytest.approx(0.5 * row["gear"])
    assert swing.positive_work == pytest.approx(swing.net_work, rel=0.05)  # the motor barely brakes
    theory = resonance.linear_swing_cost(row["stiffness"], row["damping"], row["inertia"], row["natural_frequency_hz"])
    assert swing.cost_per_rad2 == pytest.approx(theory, rel=0.25)
    assert 0.1 < swing.amplitude < 0.6


def test_less_damping_makes_a_swing_cheaper():
    costs = {s: resonance.driven_swing("lh_thigh", 3.0, springs=s).cost_per_rad2 for s in ("min", "max")}
    assert costs["max"] < costs["min"]


def test_driven_swing_rejects_bad_input():
    with pytest.raises(ValueError, match="joint"):
        resonance.driven_swing("tail", 3.0)
    with pytest.raises(ValueError, match="frequency"):
        resonance.driven_swing("lh_thigh", 0.0)
    with pytest.raises(ValueError):
        resonance.driven_swing("lh_thigh", 3.0, ctrl=1.5)
