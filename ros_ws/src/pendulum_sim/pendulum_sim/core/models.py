"""The plant models the stack knows, selected by name (the plant node's ``model`` parameter).

Every model module follows one protocol: ``NAME``, ``JOINT_NAMES``, ``ACTUATED``,
a frozen parameter dataclass with ``from_dict``/``n_inputs``, ``PARAMETER_SETS``,
``dynamics(t, x, u, params)``, ``mass_matrix``, ``total_energy``,
``pendulum_energy``, ``EQUILIBRIA`` and ``default_initial_state()``.
"""

from collections.abc import Mapping
import dataclasses
import importlib
from types import ModuleType
from typing import Any

MODEL_MODULES = {
    'furuta': 'pendulum_sim.core.furuta',
    'double_furuta': 'pendulum_sim.core.double_furuta',
    'spherical_scara': 'pendulum_sim.core.spherical_scara',
}


def load_model(name: str) -> ModuleType:
    """The model module registered under ``name``.

    Raises
    ------
    ValueError
        For a name that is not registered.
    """
    try:
        return importlib.import_module(MODEL_MODULES[name])
    except KeyError:
        raise ValueError(
            f'unknown model {name!r}; known models: {", ".join(sorted(MODEL_MODULES))}'
        ) from None


def params_class(module: ModuleType) -> type:
    """The parameter dataclass of a model module (the one in its ``PARAMETER_SETS``)."""
    return type(next(iter(module.PARAMETER_SETS.values())))


def make_params(module: ModuleType, parameter_set: str = '',
                overrides: Mapping[str, Any] | None = None) -> Any:
    """Parameters of a named set with some fields overridden, validated.

    Parameters
    ----------
    module : module
        A model module.
    parameter_set : str, optional
        A key of ``module.PARAMETER_SETS``; empty selects the first (the default set).
    overrides : mapping, optional
        Field values replacing those of the set.

    Raises
    ------
    ValueError
        Unknown set, unknown field or a value out of range (the model's ``from_dict``).
    """
    sets = module.PARAMETER_SETS
    if not parameter_set:
        parameter_set = next(iter(sets))
    if parameter_set not in sets:
        raise ValueError(
            f'unknown parameter set {parameter_set!r} for model {module.NAME!r}; '
            f'known: {", ".join(sets)}'
        )
    base = dataclasses.asdict(sets[parameter_set])
    base.update(overrides or {})
    return params_class(module).from_dict(base)
