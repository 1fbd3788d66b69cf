"""Declared, described and validated ROS parameters for the stack's nodes.

A node lists its parameters as :class:`ParameterSpec` entries; :func:`declare_all`
declares them with descriptors (ROS enforces ranges and read-only on its own)
and checks choices at start, and :func:`validate_change` answers
``set_parameters`` requests with the reason of a refusal. :func:`specs_from_dataclass`
writes the specs of a model or controller dataclass from its field metadata
(:mod:`pendulum_common.core.spec`), so each of those parameters is declared once.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
import math
from typing import TYPE_CHECKING, Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)

from pendulum_common.core import spec as field_specs

if TYPE_CHECKING:
    from rclpy.node import Node
    from rclpy.parameter import Parameter


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: name, default (which sets its type), description and limits.

    ``runtime``: may change while the node is configured; others only before.
    ``constraints``: the rule in words for ``ros2 param describe`` (e.g. an open bound,
    which a descriptor range cannot say); choices fill it otherwise.
    """

    name: str
    default: object
    description: str
    range: tuple = None
    choices: tuple = ()
    read_only: bool = False
    runtime: bool = False
    vector: bool = False
    constraints: str = ''

    def descriptor(self) -> ParameterDescriptor:
        """The ``ParameterDescriptor`` ROS enforces and ``ros2 param describe`` shows."""
        desc = ParameterDescriptor(description=self.description, read_only=self.read_only)
        if self.choices:
            desc.additional_constraints = 'one of: ' + ', '.join(self.choices)
        if self.constraints:
            desc.additional_constraints = self.constraints
        if self.range is not None:
            lo, hi = self.range
            if isinstance(self.default, bool):
                pass
            elif isinstance(self.default, int):
                desc.integer_range = [IntegerRange(from_value=_int64(lo), to_value=_int64(hi),
                                                   step=1)]
            else:
                desc.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                                to_value=float(hi), step=0.0)]
        return desc

    def check(self, value: object) -> str:
        """Reason why ``value`` is refused, or ``''``."""
        if self.choices and value not in self.choices:
            return f'{self.name} must be one of {", ".join(self.choices)}; got {value!r}'
        if self.vector:
            try:
                bad = [v for v in value if v != v or v in (float('inf'), float('-inf'))]
            except TypeError:
                return f'{self.name} must be a list of numbers; got {value!r}'
            if bad:
                return f'{self.name} must be finite; got {list(value)!r}'
        return ''


_INT64 = 2**63 - 1


def _int64(v):
    """An integer bound; an infinite one becomes the int64 limit of its sign."""
    if math.isinf(v):
        return _INT64 if v > 0 else -_INT64 - 1
    return int(v)


def specs_from_dataclass(cls: type, prefix: str = '',
                         read_only: bool = False) -> list[ParameterSpec]:
    """One :class:`ParameterSpec` per specified field of a dataclass (see ``core.spec``).

    Parameters
    ----------
    cls : type
        A dataclass whose fields carry :func:`pendulum_common.core.spec.field_spec` metadata.
    prefix : str, optional
        Prepended to every field name (``'golf.'``).
    read_only : bool, optional
        Applied to every spec.

    Returns
    -------
    list of ParameterSpec
        Defaults, descriptions with units, descriptor ranges (closed: ROS has no open
        bound; an open one is stated in ``constraints`` and enforced by the dataclass) and
        choices.
    """
    out = []
    for name, (spec, kind, default) in field_specs.specs(cls).items():
        if kind in (int, float) and not isinstance(default, bool):
            default = kind(default)  # the ROS type follows the field's, not the literal's
        description = spec.description or name
        if spec.unit:
            description = f'{description} [{spec.unit}]'
        out.append(ParameterSpec(
            prefix + name, default, description,
            range=(spec.low, spec.high) if spec.bounded else None,
            choices=spec.choices, read_only=read_only,
            constraints=spec.constraint()))
    return out


def declare_all(node: Node, specs: Iterable[ParameterSpec]) -> None:
    """Declare every spec on ``node``; raise ValueError for a value that breaks a choice.

    Out-of-range or wrongly typed overrides are refused by rclpy itself when
    declaring (its exception names the parameter).
    """
    for spec in specs:
        node.declare_parameter(spec.name, spec.default, spec.descriptor())
    for spec in specs:
        reason = spec.check(node.get_parameter(spec.name).value)
        if reason:
            raise ValueError(reason)


def validate_change(specs: Iterable[ParameterSpec], params: Iterable[Parameter],
                    configured: bool,
                    apply: Callable[[str, Any], object] | None = None) -> SetParametersResult:
    """Answer a ``set_parameters`` request: refuse with a reason, or accept and apply.

    Once ``configured``, only the specs marked ``runtime`` may change; ``apply(name, value)``
    is called for each of them that does.
    """
    by_name = {s.name: s for s in specs}
    runtime_names = {s.name for s in by_name.values() if s.runtime}
    for p in params:
        spec = by_name.get(p.name)
        if spec is None:
            continue
        reason = spec.check(p.value)
        if reason:
            return SetParametersResult(successful=False, reason=reason)
        if configured and p.name not in runtime_names:
            return SetParametersResult(
                successful=False,
                reason=f'{p.name} is read on configure; deactivate and clean up the node first')
    if apply is not None:
        for p in params:
            if p.name in runtime_names:
                apply(p.name, p.value)
    return SetParametersResult(successful=True)


class ConfigParameters:
    """A config dataclass of a node, declared as ``<prefix><field>`` parameters.

    Parameters
    ----------
    node : rclpy.node.Node
        The node whose parameters hold the config.
    cls : type
        The dataclass (a :class:`pendulum_common.core.spec.Specified`).
    prefix : str
        Name prefix of its parameters (``'golf.'``).
    """

    def __init__(self, node: Node, cls: type, prefix: str) -> None:
        self.node = node
        self.cls = cls
        self.prefix = prefix
        self.specs = specs_from_dataclass(cls, prefix=prefix)

    def read(self, changes: dict | None = None) -> Any:
        """The config of the node's current values, with ``changes`` (field: value) applied.

        Raises
        ------
        ValueError
            A value the dataclass refuses (the message names the field and its range).
        """
        n = len(self.prefix)
        values = {s.name[n:]: self.node.get_parameter(s.name).value for s in self.specs}
        values.update(changes or {})
        return self.cls.from_dict(values)

    def change(self, params: Iterable[Parameter],
               busy: str = '') -> tuple[Any | None, SetParametersResult]:
        """Answer the part of a ``set_parameters`` request that concerns this config.

        Returns ``(config, result)``: the new config (None if nothing of it changes or the
        change is refused) and the answer. ``busy``: why it cannot change now ('' if it can).
        """
        n = len(self.prefix)
        changes = {p.name[n:]: p.value for p in params if p.name.startswith(self.prefix)}
        if not changes:
            return None, SetParametersResult(successful=True)
        try:
            config = self.read(changes)
        except ValueError as exc:
            return None, SetParametersResult(successful=False, reason=str(exc))
        if busy:
            return None, SetParametersResult(successful=False, reason=busy)
        return config, SetParametersResult(successful=True)
