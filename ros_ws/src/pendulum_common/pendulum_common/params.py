"""Declared, described and validated ROS parameters for the stack's nodes.

A node lists its parameters as :class:`ParameterSpec` entries; :func:`declare_all`
declares them with descriptors (ROS enforces ranges and read-only on its own)
and checks choices at start, and :func:`validate_change` answers
``set_parameters`` requests with the reason of a refusal.
"""

from dataclasses import dataclass, field

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: name, default (which sets its type), description and limits.

    ``runtime``: may change while the node is configured; others only before.
    """

    name: str
    default: object
    description: str
    range: tuple = None
    choices: tuple = ()
    read_only: bool = False
    runtime: bool = False
    vector: bool = False
    extra: dict = field(default_factory=dict)

    def descriptor(self):
        desc = ParameterDescriptor(description=self.description, read_only=self.read_only)
        if self.choices:
            desc.additional_constraints = 'one of: ' + ', '.join(self.choices)
        if self.range is not None:
            lo, hi = self.range
            if isinstance(self.default, bool):
                pass
            elif isinstance(self.default, int):
                desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
            else:
                desc.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                                to_value=float(hi), step=0.0)]
        return desc

    def check(self, value):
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


def declare_all(node, specs):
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


def validate_change(specs, params, configured, runtime_names, apply=None):
    """Answer a ``set_parameters`` request: refuse with a reason, or accept and apply."""
    by_name = {s.name: s for s in specs}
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
