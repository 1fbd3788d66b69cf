"""Tests of the partial feedback linearisation (paper Sec. 3.2) on the full rotary model."""

import numpy as np
from numpy.testing import assert_allclose
from pendulum_control.core import pfl
from pendulum_sim.core import furuta
import pytest

RNG = np.random.default_rng(3)
STATES = [RNG.uniform([-7, -7, -10, -40], [7, 7, 10, 40]) for _ in range(6)]


@pytest.mark.parametrize('variant', ['lagrange', 'printed'])
@pytest.mark.parametrize('x', STATES)
@pytest.mark.parametrize('f', [-30.0, 0.0, 12.5])
def test_base_acceleration_is_f(variant, x, f):
    p = furuta.FurutaParams(variant=variant)
    u = pfl.pfl_torque(x, f, p)
    dx = furuta.dynamics(0.0, x, [u], p)
    assert_allclose(dx[2], f, atol=1e-9)
    assert_allclose(dx[3], pfl.pendulum_acceleration(x, f, p), rtol=1e-9, atol=1e-9)
    assert_allclose(pfl.base_acceleration(x, u, p), f, atol=1e-9)


@pytest.mark.parametrize('speed', [10.0, 35.0])
def test_reaction_of_spinning_pendulum_in_torque(speed):
    p = furuta.FurutaParams()
    x = np.array([0.0, np.pi / 2, 0.0, speed])
    # Pendulum horizontal: no coupling through M, the arm carries the centripetal load alone.
    assert_allclose(pfl.pfl_torque(x, 0.0, p), -p.m1 * p.L0 * p.l1 * speed**2, rtol=1e-9)


@pytest.mark.parametrize('variant', furuta.VARIANTS)
def test_torque_is_the_matrix_formula_bit_for_bit(variant):
    p = furuta.FurutaParams(variant=variant)
    rng = np.random.default_rng(5)
    for x, f in zip(rng.uniform([-7, -7, -20, -40], [7, 7, 20, 40], (500, 4)),
                    rng.uniform(-30.0, 30.0, 500), strict=True):
        m = furuta.mass_matrix(x[:2], p)
        b = furuta.bias(x[:2], x[2:], p)
        r = m[0, 1] / m[1, 1]
        assert pfl.pfl_torque(x, f, p) == float((m[0, 0] - r * m[1, 0]) * f - r * b[1] + b[0])
