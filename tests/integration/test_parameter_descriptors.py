"""Controller parameters declared from the dataclasses: ranges visible, enforced at run time."""

import math

from pendulum_control.controller_node import ControllerNode
from pendulum_control.core.double_transfer import DoubleConfig
from pendulum_control.core.golf import GolfConfig
from pendulum_control.core.spherical_lqg import SphericalLqgConfig
import pytest
from rclpy.parameter import Parameter


def controller(env, experiment):
    node = ControllerNode(context=env.context, parameter_overrides=[
        Parameter('experiment', value=experiment)])
    env.add(node)
    return node


@pytest.mark.parametrize('experiment, prefix, cls', [
    ('golf', 'golf.', GolfConfig),
    ('double_transfer', 'double.', DoubleConfig),
    ('spherical_balance', 'lqg.', SphericalLqgConfig),
])
def test_every_config_field_is_described_with_its_range(ros_env, experiment, prefix, cls):
    node = controller(ros_env, experiment)
    defaults = cls().to_dict()
    names = [prefix + n for n in defaults]
    for name, desc in zip(names, node.describe_parameters(names), strict=True):
        assert desc.description, name
        assert desc.additional_constraints, name
        assert desc.floating_point_range or desc.integer_range, name
        assert node.get_parameter(name).value == defaults[name[len(prefix):]]
    alpha = node.describe_parameter('golf.alpha') if experiment == 'golf' else None
    if alpha is not None:
        assert alpha.description.endswith('[rad/s^2]')
        r = alpha.floating_point_range[0]
        assert (r.from_value, r.to_value) == (0.0, 200.0)
        assert alpha.additional_constraints == 'in (0, 200] rad/s^2'


def test_golf_changes_are_refused_with_the_reason(ros_env):
    node = controller(ros_env, 'golf')
    out_of_range = node.set_parameters([Parameter('golf.alpha', value=-3.0)])[0]
    assert not out_of_range.successful and 'golf.alpha' in out_of_range.reason
    open_bound = node.set_parameters([Parameter('golf.alpha', value=0.0)])[0]
    assert not open_bound.successful
    assert 'alpha must be in (0, 200] rad/s^2; got 0.0' in open_bound.reason
    relation = node.set_parameters([Parameter('golf.kd', value=1.0)])[0]
    assert not relation.successful and 'kd must exceed' in relation.reason
    ok = node.set_parameters([Parameter('golf.alpha', value=40.0)])[0]
    assert ok.successful and node.experiment.config.alpha == 40.0


def test_double_and_lqg_changes_are_refused(ros_env):
    node = controller(ros_env, 'double_transfer')
    bad = node.set_parameters([Parameter('double.lc_turns', value=0)])[0]
    assert not bad.successful and 'double.lc_turns' in bad.reason
    ok = node.set_parameters([Parameter('double.dwell', value=1.0)])[0]
    assert ok.successful and math.isclose(node.experiment.config.dwell, 1.0)


def test_lqg_parameters_are_read_only(ros_env):
    node = controller(ros_env, 'spherical_balance')
    assert node.describe_parameter('lqg.q_arm').read_only
    refused = node.set_parameters([Parameter('lqg.q_arm', value=10.0)])[0]
    assert not refused.successful
