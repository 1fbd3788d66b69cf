"""Every model parameter dataclass, and Imperfections, refuses a bad value when it is built."""

import dataclasses
import math

import numpy as np
from pendulum_sim.core import double_furuta, furuta, spherical_scara
from pendulum_sim.core.ball import Ball
from pendulum_sim.core.batch import coefficients, furuta_rk4_scalar
from pendulum_sim.core.hardware import Imperfections
import pytest


@pytest.mark.parametrize('cls, kw, message', [
    (furuta.FurutaParams, {'m1': -1.0}, r'^FurutaParams: m1 must be > 0 kg; got -1\.0$'),
    (furuta.FurutaParams, {'L0': 0.0}, 'L0 must be > 0 m'),
    (furuta.FurutaParams, {'d1': -1e-4}, r'd1 must be >= 0 N m s/rad'),
    (furuta.FurutaParams, {'g': math.nan}, 'g must be a finite number'),
    (furuta.FurutaParams, {'variant': 'paper'}, 'variant must be one of lagrange, printed'),
    (double_furuta.DoubleFurutaParams, {'m2': 0.0}, 'm2 must be > 0 kg'),
    (double_furuta.DoubleFurutaParams, {'Ja1': -1e-9}, 'Ja1 must be >= 0 kg m'),
    (double_furuta.DoubleFurutaParams, {'d0': True}, 'd0 must be a finite number'),
    (spherical_scara.SphericalScaraParams, {'v_coulomb': 0.0}, 'v_coulomb must be > 0 rad/s'),
    (spherical_scara.SphericalScaraParams, {'Fc1': -0.1}, 'Fc1 must be >= 0 N m'),
    (Imperfections, {'command_drop_probability': 1.0},
     r'command_drop_probability must be in \[0, 0\.99\]; got 1\.0'),
    (Imperfections, {'actuation_delay': 1.5}, r'actuation_delay must be in \[0, 1\] s'),
    (Imperfections, {'parameter_mismatch': -0.1}, 'parameter_mismatch must be in'),
    (Imperfections, {'position_noise_std': math.inf}, 'position_noise_std must be a finite'),
    (Imperfections, {'encoder_counts': 2.5}, 'encoder_counts must be a whole number'),
    (Imperfections, {'encoder_counts': -1}, r'encoder_counts must be in \[0, 16777216\]'),
    (Imperfections, {'seed': -1}, r'seed must be in \[0, 2147483647\]'),
    (Ball, {'mass': 0.0}, r'^Ball: mass must be > 0 kg; got 0\.0$'),
    (Ball, {'inertia_factor': math.nan}, 'inertia_factor must be a finite number'),
])
def test_construction_refuses_a_bad_value(cls, kw, message):
    with pytest.raises(ValueError, match=message) as err:
        cls(**kw)
    assert '\n' not in str(err.value)


@pytest.mark.parametrize('cls', [furuta.FurutaParams, double_furuta.DoubleFurutaParams,
                                 spherical_scara.SphericalScaraParams, Imperfections])
def test_defaults_are_valid_and_round_trip(cls):
    params = cls()
    assert dataclasses.replace(params) == params
    if hasattr(cls, 'from_dict'):
        assert cls.from_dict(params.to_dict()) == params
        with pytest.raises(ValueError, match=r'unknown key\(s\) \[.nope.\]; allowed'):
            cls.from_dict({'nope': 1.0})


@pytest.mark.parametrize('cls', [furuta.FurutaParams, double_furuta.DoubleFurutaParams,
                                 spherical_scara.SphericalScaraParams, Imperfections])
def test_every_field_is_documented_from_its_spec(cls):
    for f in dataclasses.fields(cls):
        assert f'    {f.name} : ' in cls.__doc__


def test_imperfections_in_range_are_accepted():
    imp = Imperfections(encoder_counts=2048, position_noise_std=1e-3, velocity_noise_std=0.01,
                        actuation_delay=1.0, command_drop_probability=0.0,
                        parameter_mismatch=0.1, seed=7)
    assert imp.encoder_counts == 2048
    assert Imperfections(encoder_counts=1024.0).encoder_counts == 1024.0


def test_batch_refuses_an_unknown_variant():
    """The fast path must not quietly pick the printed model for a misspelt variant."""
    p = furuta.FurutaParams()
    object.__setattr__(p, 'variant', 'lagrangian')  # past the dataclass's own check
    with pytest.raises(ValueError, match="variant must be one of lagrange, printed; got 'lag"):
        coefficients(p)
    with pytest.raises(ValueError, match='variant'):
        furuta_rk4_scalar([0.0, math.pi, 0.0, 0.0], 0.0, 0.0015, p)


def test_batch_accepts_a_validated_spread():
    spread = dataclasses.replace(furuta.FurutaParams(), m1=np.array([0.5, 0.55]))
    assert coefficients(spread)['lagrange']
    with pytest.raises(ValueError, match='m1 must be > 0 kg'):
        dataclasses.replace(furuta.FurutaParams(), m1=np.array([0.5, 0.0]))
