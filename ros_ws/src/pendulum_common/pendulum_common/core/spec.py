"""One declaration per parameter: unit, range and description as dataclass field metadata.

A model or controller dataclass declares each field once with :func:`field_spec` (or its
shorthands :func:`positive` and :func:`non_negative`) and calls :func:`validate` in
``__post_init__``; :func:`from_mapping` builds it from a mapping (a YAML file, ROS
parameters) and rejects unknown keys. The node side,
:func:`pendulum_common.params.specs_from_dataclass`, turns the same metadata into
``ParameterDescriptor`` ranges, so ``ros2 param describe`` shows what the dataclass enforces.

Plain Python (numpy only): the ``core`` modules of the other packages import it.

Example
-------
>>> from dataclasses import dataclass
>>> @dataclass(frozen=True)
... class Pump:
...     gain: float = field_spec(10.0, unit='1/s', range=(0.0, 100.0), open='low',
...                              description='Pump gain')
...     def __post_init__(self):
...         validate(self)
>>> Pump(gain=0.0)
Traceback (most recent call last):
...
ValueError: Pump: gain must be in (0, 100] 1/s; got 0.0
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any

import numpy as np

#: Key of the :class:`FieldSpec` in a dataclass field's ``metadata``.
SPEC_KEY = 'pendulum_spec'

_OPEN = {'': (False, False), 'low': (True, False), 'high': (False, True), 'both': (True, True)}


@dataclasses.dataclass(frozen=True)
class FieldSpec:
    """What a field may hold, and what it means.

    Attributes
    ----------
    unit : str
        Unit of the value (``''``: dimensionless or not a number).
    low, high : float
        Bounds of the allowed interval (``-inf``/``inf``: unbounded).
    low_open, high_open : bool
        Whether the bound itself is excluded.
    description : str
        One line telling what the value is.
    choices : tuple of str
        Allowed values of a string field (empty: any string).
    """

    unit: str = ''
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    description: str = ''
    choices: tuple = ()

    @property
    def bounded(self) -> bool:
        """True if either bound is finite."""
        return math.isfinite(self.low) or math.isfinite(self.high)

    def constraint(self) -> str:
        """The rule as text: ``'in (0, 200] rad/s^2'``, ``'> 0 kg'``, ``'one of a, b'``."""
        if self.choices:
            return 'one of ' + ', '.join(self.choices)
        unit = f' {self.unit}' if self.unit else ''
        lo, hi = math.isfinite(self.low), math.isfinite(self.high)
        low, high = _number(self.low), _number(self.high)
        if lo and hi:
            return (f'in {"(" if self.low_open else "["}{low}, {high}'
                    f'{")" if self.high_open else "]"}{unit}')
        if lo:
            return f'{">" if self.low_open else ">="} {low}{unit}'
        if hi:
            return f'{"<" if self.high_open else "<="} {high}{unit}'
        return 'finite' + (f' ({self.unit})' if self.unit else '')

    def contains(self, v: float) -> bool:
        """Whether the number ``v`` lies in the interval."""
        return ((v > self.low if self.low_open else v >= self.low)
                and (v < self.high if self.high_open else v <= self.high))

    def check(self, name: str, value: Any, kind: type) -> str:
        """Reason why ``value`` is not allowed for a field of type ``kind``, or ``''``.

        Parameters
        ----------
        name : str
            Field name, used in the reason.
        value : object
            The value. A numeric field also accepts a numpy array (a parameter spread),
            checked entry by entry.
        kind : type
            ``float``, ``int``, ``bool`` or ``str``.
        """
        if kind is str:
            if not isinstance(value, str):
                return f'{name} must be a string; got {value!r}'
            if self.choices and value not in self.choices:
                return f'{name} must be {self.constraint()}; got {value!r}'
            return ''
        if kind is bool:
            return '' if isinstance(value, bool) else f'{name} must be true or false; got {value!r}'
        numbers_ = _as_numbers(value)
        if numbers_ is None or not all(math.isfinite(v) for v in numbers_):
            return f'{name} must be a finite number; got {value!r}'
        if kind is int and not all(v.is_integer() for v in numbers_):
            return f'{name} must be a whole number; got {value!r}'
        if not all(self.contains(v) for v in numbers_):
            return f'{name} must be {self.constraint()}; got {value!r}'
        return ''


def _number(v: float) -> str:
    """A bound as written: whole numbers in full (an encoder's 16777216 counts), others short."""
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else f'{v:g}'


def _as_numbers(value: Any) -> list[float] | None:
    """The real numbers in ``value`` (a number or a numeric array), or None."""
    if isinstance(value, (bool, np.bool_)):
        return None
    if isinstance(value, numbers.Real):
        return [float(value)]
    if isinstance(value, np.ndarray) and value.dtype.kind in 'iuf' and value.size:
        return [float(v) for v in value.ravel()]
    return None


def field_spec(default: Any, *, unit: str = '', range: tuple | None = None,
               open: str = '', description: str = '',
               choices: tuple = ()) -> Any:
    """A dataclass field with a default and its :class:`FieldSpec` as metadata.

    Parameters
    ----------
    default : float, int, bool or str
        The default; its type is the field's type for validation and for ROS.
    unit : str, optional
        Unit of the value, e.g. ``'rad/s'``.
    range : (low, high), optional
        Allowed interval; ``None`` for an unbounded side. Closed unless ``open`` says otherwise.
    open : {'', 'low', 'high', 'both'}, optional
        Which bounds are excluded.
    description : str, optional
        One line telling what the value is.
    choices : tuple of str, optional
        The allowed values of a string field.

    Returns
    -------
    dataclasses.Field
    """
    if open not in _OPEN:
        raise ValueError(f'open must be one of {", ".join(map(repr, _OPEN))}; got {open!r}')
    low, high = range if range is not None else (None, None)
    low_open, high_open = _OPEN[open]
    spec = FieldSpec(unit=unit, low=-math.inf if low is None else float(low),
                     high=math.inf if high is None else float(high),
                     low_open=low_open, high_open=high_open, description=description,
                     choices=tuple(choices))
    return dataclasses.field(default=default, metadata={SPEC_KEY: spec})


def positive(default: float, unit: str = '', description: str = '') -> Any:
    """A float field that must be finite and ``> 0`` (a length, a mass, a gain)."""
    return field_spec(default, unit=unit, range=(0.0, None), open='low', description=description)


def non_negative(default: float, unit: str = '', description: str = '') -> Any:
    """A float field that must be finite and ``>= 0`` (a friction, a noise level)."""
    return field_spec(default, unit=unit, range=(0.0, None), description=description)


def spec_of(f: dataclasses.Field) -> FieldSpec | None:
    """The :class:`FieldSpec` of a dataclass field, or None."""
    return f.metadata.get(SPEC_KEY)


_KINDS = {'bool': bool, 'int': int, 'float': float, 'str': str}


def kind_of(f: dataclasses.Field) -> type:
    """The value type of a field (``bool``, ``int``, ``float`` or ``str``).

    Its annotation if that is one of these (also as a string, under postponed evaluation),
    else the type of its default, else ``float``.
    """
    annotated = _KINDS.get(f.type) if isinstance(f.type, str) else f.type
    if annotated in _KINDS.values():
        return annotated
    if f.default is not dataclasses.MISSING:
        for kind in _KINDS.values():
            if isinstance(f.default, kind):
                return kind
    return float


def specs(cls_or_instance: Any) -> dict[str, tuple[FieldSpec, type, Any]]:
    """``{field name: (FieldSpec, kind, default)}`` of the fields that have a spec."""
    return {f.name: (spec_of(f), kind_of(f), f.default)
            for f in dataclasses.fields(cls_or_instance) if spec_of(f) is not None}


def validate(instance: Any) -> None:
    """Check every specified field of a dataclass instance.

    Raises
    ------
    ValueError
        One line, ``'<Class>: <field> must be in [lo, hi] <unit>; got <value>'``, for the
        first field that breaks its spec.
    """
    for name, (spec, kind, _) in specs(instance).items():
        reason = spec.check(name, getattr(instance, name), kind)
        if reason:
            raise ValueError(f'{type(instance).__name__}: {reason}')


def _coerce(value: Any, kind: type) -> Any:
    """``value`` as ``kind`` where that is lossless and obvious; otherwise unchanged."""
    if isinstance(value, (bool, np.bool_)) or isinstance(value, np.ndarray):
        return value
    if kind is float:
        if isinstance(value, numbers.Real):
            return float(value)
        if isinstance(value, str):  # YAML 1.1 reads 1e-3 as a string
            try:
                return float(value)
            except ValueError:
                return value
    if kind is int and isinstance(value, numbers.Real) and float(value).is_integer():
        return int(value)
    return value


def from_mapping(cls: type, d: Any) -> Any:
    """Build dataclass ``cls`` from a mapping of some of its fields (the rest take defaults).

    Numbers are converted to the field's type where that loses nothing (``40`` for a float
    field, ``3.0`` for an int field); the dataclass validates the result.

    Raises
    ------
    ValueError
        Unknown key (the message lists the allowed ones), or a value the dataclass refuses.
    """
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(d) - set(fields))
    if unknown:
        raise ValueError(f'{cls.__name__}: unknown key(s) {unknown}; allowed: {list(fields)}')
    return cls(**{k: _coerce(v, kind_of(fields[k])) for k, v in d.items()})


def to_mapping(instance: Any) -> dict[str, Any]:
    """Plain ``dict`` of a dataclass's fields (round-trips through :func:`from_mapping`)."""
    return {f.name: getattr(instance, f.name) for f in dataclasses.fields(instance)}


def document_fields(cls: type) -> type:
    """Class decorator: append a numpydoc ``Attributes`` section written from the specs.

    So the descriptions, units and ranges are written once, in the fields, and still read
    in ``help()`` and the docs.
    """
    lines = ['', '', '    Attributes', '    ----------']
    for name, (spec, kind, _) in specs(cls).items():
        lines.append(f'    {name} : {kind.__name__}')
        text = spec.description.rstrip('.') if spec.description else name
        lines.append(f'        {text}; {spec.constraint()}.')
    cls.__doc__ = (cls.__doc__ or cls.__name__).rstrip() + '\n'.join(lines) + '\n'
    return cls


class Specified:
    """Base of a dataclass whose fields carry specs: validated at construction, built from
    and written to plain mappings.

    A subclass with rules over several fields extends ``__post_init__`` and calls this one
    first.
    """

    def __post_init__(self) -> None:
        validate(self)

    @classmethod
    def from_dict(cls, d: Any) -> Any:
        """Build from a mapping of field names (missing ones take the defaults).

        Raises
        ------
        ValueError
            Unknown key (the message lists the allowed ones), or a value out of its spec.
        """
        return from_mapping(cls, d)

    def to_dict(self) -> dict[str, Any]:
        """Plain ``dict`` of the fields (round-trips through :meth:`from_dict`)."""
        return to_mapping(self)
