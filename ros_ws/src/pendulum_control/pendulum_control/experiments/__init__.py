"""The experiments the controller node can run, one at a time, selected by name.

An experiment is a class constructed with the controller node. It declares its
own parameters (validated), creates its subscriptions, publishers and action
servers on that node, and commands the plant only while it is armed. The node
itself only selects, holds and tears down the experiment.

An experiment that can run composed (in the plant's process, called from its loop) takes
``in_process=True`` and offers ``answer(state) -> JointCommand | None`` and
``on_impact(impact)``, the per-tick step its ``joint_states`` subscription runs otherwise; its
class attribute ``cannot_compose`` is then ''. Otherwise ``cannot_compose`` says why not.
"""

import importlib

EXPERIMENTS = {
    'golf': 'pendulum_control.experiments.golf:GolfExperiment',
    'double_transfer': 'pendulum_control.experiments.double_transfer:DoubleTransferExperiment',
    'spherical_balance': 'pendulum_control.experiments.spherical_balance:SphericalBalanceExperiment',  # noqa: E501
}


def load_experiment(name: str) -> type:
    """The experiment class registered under ``name``; ValueError for an unknown one."""
    try:
        module, cls = EXPERIMENTS[name].split(':')
    except KeyError:
        raise ValueError(f'unknown experiment {name!r}; known experiments: '
                         f'{", ".join(sorted(EXPERIMENTS))}') from None
    return getattr(importlib.import_module(module), cls)
