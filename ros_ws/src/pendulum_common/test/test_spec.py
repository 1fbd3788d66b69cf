"""One declaration per parameter: field metadata gives the validator, the docs and the ROS specs."""

from dataclasses import dataclass, replace
import math

import numpy as np
from pendulum_common.core.spec import (
    FieldSpec,
    document_fields,
    field_spec,
    from_mapping,
    non_negative,
    positive,
    specs,
    to_mapping,
    validate,
)
from pendulum_common.params import specs_from_dataclass
import pytest


@document_fields
@dataclass(frozen=True)
class Rig:
    """A made-up rig."""

    gain: float = field_spec(10.0, unit='1/s', range=(0.0, 100.0), open='low',
                             description='Pump gain')
    angle: float = field_spec(0.0, unit='rad', range=(-math.pi, math.pi), description='Angle')
    mass: float = positive(0.5, 'kg', 'Mass')
    friction: float = non_negative(0.0, 'N m s/rad', 'Friction')
    share: float = field_spec(0.0, range=(0.0, 1.0), open='high', description='Share')
    counts: int = field_spec(0, range=(0, None), description='Encoder counts')
    mode: str = field_spec('fast', choices=('fast', 'slow'), description='Mode')
    label: str = 'not specified'

    def __post_init__(self):
        validate(self)


@pytest.mark.parametrize('kw, message', [
    ({'gain': 0.0}, r'^Rig: gain must be in \(0, 100\] 1/s; got 0\.0$'),
    ({'gain': 100.5}, r'gain must be in \(0, 100\] 1/s; got 100\.5'),
    ({'angle': 4.0}, r'angle must be in \[-3\.14159, 3\.14159\] rad; got 4\.0'),
    ({'mass': 0.0}, r'mass must be > 0 kg; got 0\.0'),
    ({'mass': -1}, r'mass must be > 0 kg; got -1'),
    ({'friction': -1e-3}, r'friction must be >= 0 N m s/rad; got -0\.001'),
    ({'share': 1.0}, r'share must be in \[0, 1\); got 1\.0'),
    ({'counts': -1}, r'counts must be >= 0; got -1'),
    ({'counts': 2.5}, r'counts must be a whole number; got 2\.5'),
    ({'mass': math.nan}, r'mass must be a finite number; got nan'),
    ({'gain': math.inf}, r'gain must be a finite number; got inf'),
    ({'gain': True}, r'gain must be a finite number; got True'),
    ({'gain': None}, r'gain must be a finite number; got None'),
    ({'gain': 'x'}, r"gain must be a finite number; got 'x'"),
    ({'mode': 'warp'}, r"mode must be one of fast, slow; got 'warp'"),
    ({'mode': 3}, r'mode must be a string; got 3'),
])
def test_construction_refuses_a_value_out_of_its_spec(kw, message):
    with pytest.raises(ValueError, match=message) as err:
        Rig(**kw)
    assert '\n' not in str(err.value)


@pytest.mark.parametrize('kw', [
    {}, {'gain': 100.0}, {'gain': 1e-9}, {'angle': -math.pi}, {'angle': math.pi},
    {'friction': 0.0}, {'share': 0.0}, {'share': 0.999}, {'counts': 2048}, {'counts': 4.0},
    {'mode': 'slow'}, {'mass': 3}, {'label': 12},
])
def test_values_in_their_spec_are_accepted(kw):
    assert Rig(**kw)


def test_spreads_are_checked_entry_by_entry():
    assert replace(Rig(), mass=np.array([0.4, 0.5, 0.6])).mass.shape == (3,)
    with pytest.raises(ValueError, match=r'mass must be > 0 kg; got array'):
        replace(Rig(), mass=np.array([0.4, -0.5]))
    with pytest.raises(ValueError, match='finite'):
        replace(Rig(), mass=np.array([0.4, np.nan]))


def test_from_mapping_converts_and_rejects_unknown_keys():
    rig = from_mapping(Rig, {'gain': 40, 'counts': 1024.0, 'mass': '1e-3'})
    assert rig.gain == 40.0 and isinstance(rig.gain, float)
    assert rig.counts == 1024 and isinstance(rig.counts, int)
    assert rig.mass == 1e-3  # YAML 1.1 reads 1e-3 as a string
    assert from_mapping(Rig, to_mapping(rig)) == rig
    with pytest.raises(ValueError, match=r"Rig: unknown key\(s\) \['bogus'\]; allowed: \['gain'"):
        from_mapping(Rig, {'bogus': 1.0})
    with pytest.raises(ValueError, match='gain must be in'):
        from_mapping(Rig, {'gain': -40})


def test_specs_list_only_specified_fields():
    table = specs(Rig)
    assert list(table) == ['gain', 'angle', 'mass', 'friction', 'share', 'counts', 'mode']
    spec, kind, default = table['counts']
    assert isinstance(spec, FieldSpec) and kind is int and default == 0


def test_docstring_attributes_come_from_the_specs():
    doc = Rig.__doc__
    assert doc.startswith('A made-up rig.')
    assert ('    Attributes\n    ----------\n    gain : float\n'
            '        Pump gain; in (0, 100] 1/s.') in doc
    assert 'mode : str\n        Mode; one of fast, slow.' in doc


@pytest.mark.parametrize('spec, text', [
    (FieldSpec(unit='m', low=0.0, high=1.0), 'in [0, 1] m'),
    (FieldSpec(low=0.0, high=1.0, low_open=True, high_open=True), 'in (0, 1)'),
    (FieldSpec(unit='kg', low=0.0, low_open=True), '> 0 kg'),
    (FieldSpec(high=5.0), '<= 5'),
    (FieldSpec(unit='s'), 'finite (s)'),
    (FieldSpec(choices=('a', 'b')), 'one of a, b'),
])
def test_constraint_text(spec, text):
    assert spec.constraint() == text


def test_open_must_name_a_side():
    with pytest.raises(ValueError, match='open must be one of'):
        field_spec(1.0, range=(0.0, 2.0), open='left')


def test_parameter_specs_carry_ranges_units_and_descriptions():
    by_name = {s.name: s for s in specs_from_dataclass(Rig, prefix='rig.', read_only=True)}
    assert list(by_name) == ['rig.gain', 'rig.angle', 'rig.mass', 'rig.friction', 'rig.share',
                             'rig.counts', 'rig.mode']
    gain = by_name['rig.gain'].descriptor()
    assert gain.description == 'Pump gain [1/s]'
    assert gain.read_only
    assert (gain.floating_point_range[0].from_value, gain.floating_point_range[0].to_value) == (
        0.0, 100.0)
    assert gain.additional_constraints == 'in (0, 100] 1/s'
    mass = by_name['rig.mass'].descriptor().floating_point_range[0]
    assert (mass.from_value, mass.to_value) == (0.0, math.inf)
    counts = by_name['rig.counts'].descriptor().integer_range[0]
    assert (counts.from_value, counts.to_value, counts.step) == (0, 2**63 - 1, 1)
    mode = by_name['rig.mode']
    assert mode.choices == ('fast', 'slow') and mode.default == 'fast'
    assert mode.descriptor().additional_constraints == 'one of fast, slow'
    assert mode.check('warp') and not mode.check('slow')


def test_the_annotation_sets_the_type():
    @dataclass
    class Loose:
        rate: float = field_spec(2, unit='Hz', range=(0, 10))
        count: 'int' = field_spec(3, range=(0, 10))

    assert Loose(rate=2.5).rate == 2.5
    with pytest.raises(ValueError, match='count must be a whole number'):
        validate(Loose(count=2.5))
    rate, count = specs_from_dataclass(Loose)
    assert rate.default == 2.0 and isinstance(rate.default, float)
    assert rate.descriptor().floating_point_range and not rate.descriptor().integer_range
    assert count.default == 3 and count.descriptor().integer_range
