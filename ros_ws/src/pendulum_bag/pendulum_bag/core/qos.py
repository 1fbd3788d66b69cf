"""QoS profiles as plain dicts and their YAML form in rosbag2's ``offered_qos_profiles``.

Jazzy's rosbag2 writes a YAML list with one entry per publisher, policies spelled as names
(``keep_last``, ``reliable``, ``volatile``, ``automatic``) and durations as ``sec``/``nsec``,
infinite being ``sec: 9223372036, nsec: 854775807``. A profile here is a dict with the keys of
:data:`DEFAULT_PROFILE`, durations in integer nanoseconds; the node layer converts rclpy's
``QoSProfile`` to and from it, so this module stays free of rclpy.
"""

from collections.abc import Mapping, Sequence
from typing import Any

import yaml

INFINITE_NS = 9223372036854775807  # RMW_DURATION_INFINITE: 9223372036 s + 854775807 ns

HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
LIVELINESS = ('system_default', 'automatic', 'manual_by_topic', 'unknown', 'best_available')

DEFAULT_PROFILE = {
    'history': 'keep_last',
    'depth': 10,
    'reliability': 'reliable',
    'durability': 'volatile',
    'deadline': INFINITE_NS,
    'lifespan': INFINITE_NS,
    'liveliness': 'automatic',
    'liveliness_lease_duration': INFINITE_NS,
    'avoid_ros_namespace_conventions': False,
}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
_CHOICES = {
    'history': HISTORY, 'reliability': RELIABILITY,
    'durability': DURABILITY, 'liveliness': LIVELINESS,
}


def _duration_ns(value):
    # 0 means "default" in rmw and is written as 0/0; anything at or past the maximum as infinite.
    ns = int(value)
    if ns < 0 or ns >= INFINITE_NS:
        return INFINITE_NS
    return ns


def normalize_profile(profile: Mapping[str, Any]) -> dict[str, Any]:
    """Complete and check a QoS profile dict.

    Parameters
    ----------
    profile : dict
        Any subset of the keys of :data:`DEFAULT_PROFILE`.

    Returns
    -------
    dict
        A new dict with every key.

    Raises
    ------
    ValueError
        On an unknown key or policy name.
    """
    unknown = set(profile) - set(DEFAULT_PROFILE)
    if unknown:
        raise ValueError(f'unknown QoS keys: {sorted(unknown)}')
    result = dict(DEFAULT_PROFILE)
    result.update(profile)
    for key, choices in _CHOICES.items():
        result[key] = str(result[key]).lower()
        if result[key] not in choices:
            raise ValueError(f'QoS {key} must be one of {choices}, not {result[key]!r}')
    result['depth'] = int(result['depth'])
    for key in _DURATIONS:
        result[key] = _duration_ns(result[key])
    result['avoid_ros_namespace_conventions'] = bool(result['avoid_ros_namespace_conventions'])
    return result


def _duration_yaml(ns, indent):
    sec, nsec = divmod(ns, 1_000_000_000)
    return f'{indent}  sec: {sec}\n{indent}  nsec: {nsec}\n'


def profiles_to_yaml(profiles: Sequence[Mapping[str, Any]]) -> str:
    """The ``offered_qos_profiles`` YAML text of a list of profiles, laid out as rosbag2 does.

    Parameters
    ----------
    profiles : list of dict

    Returns
    -------
    str
        ``'[]'`` for an empty list, as yaml-cpp emits it.
    """
    if not profiles:
        return '[]'
    lines = []
    for raw in profiles:
        p = normalize_profile(raw)
        text = (
            f'- history: {p["history"]}\n'
            f'  depth: {p["depth"]}\n'
            f'  reliability: {p["reliability"]}\n'
            f'  durability: {p["durability"]}\n'
            '  deadline:\n' + _duration_yaml(p['deadline'], '  ')
            + '  lifespan:\n' + _duration_yaml(p['lifespan'], '  ')
            + f'  liveliness: {p["liveliness"]}\n'
            '  liveliness_lease_duration:\n' + _duration_yaml(p['liveliness_lease_duration'], '  ')
            + '  avoid_ros_namespace_conventions: '
            + ('true' if p['avoid_ros_namespace_conventions'] else 'false')
        )
        lines.append(text)
    return '\n'.join(lines)


_LEGACY_NUMBERS = {  # rosbag2 before Iron wrote the rmw enum values as integers
    'history': HISTORY, 'reliability': RELIABILITY, 'durability': DURABILITY,
    'liveliness': ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic',
                   'unknown', 'best_available'),
}


def profiles_from_yaml(text: str) -> list[dict[str, Any]]:
    """Parse ``offered_qos_profiles`` (either the name or the older integer spelling).

    Parameters
    ----------
    text : str

    Returns
    -------
    list of dict
        Normalised profiles; unparseable entries are dropped (the player falls back to defaults).
    """
    if not text:
        return []
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return []
    if not isinstance(data, list):
        return []
    result = []
    for entry in data:
        if not isinstance(entry, dict):
            continue
        profile = {}
        try:
            for key in DEFAULT_PROFILE:
                if key not in entry:
                    continue
                value = entry[key]
                if key in _DURATIONS:
                    if isinstance(value, dict):
                        value = int(value.get('sec', 0)) * 1_000_000_000 + int(value.get('nsec', 0))
                elif key in _LEGACY_NUMBERS and isinstance(value, int):
                    value = _LEGACY_NUMBERS[key][value]
                profile[key] = value
            result.append(normalize_profile(profile))
        except (ValueError, TypeError, IndexError):
            continue
    return result


def merge_offered(profiles: Sequence[Mapping[str, Any]], depth: int = 10) -> dict[str, Any]:
    """A profile compatible with all the given offers, the way rosbag2 adapts its requests.

    Reliable only if every offer is reliable, transient-local only if every offer is, so that
    a best-effort or volatile publisher still matches. The history is chosen here, never taken
    from the offers (``unknown`` is what discovery reports for remote publishers and rclpy
    refuses it).

    Parameters
    ----------
    profiles : list of dict
        Offered profiles (possibly empty: then the defaults).
    depth : int
        History depth of the result; ``0`` asks for keep-all (a reader that never overwrites
        what it has not taken: a reliable writer then waits for it instead).

    Returns
    -------
    dict
    """
    if int(depth) < 0:
        raise ValueError(f'depth must be >= 0, got {depth}')
    result = dict(DEFAULT_PROFILE)
    result['depth'] = int(depth)
    if result['depth'] == 0:
        result['history'] = 'keep_all'
    offers = [normalize_profile(p) for p in profiles]
    if offers:
        if all(p['reliability'] == 'reliable' for p in offers):
            result['reliability'] = 'reliable'
        else:
            result['reliability'] = 'best_effort'
        if all(p['durability'] == 'transient_local' for p in offers):
            result['durability'] = 'transient_local'
        else:
            result['durability'] = 'volatile'
    return result


def replay_profile(profiles: Sequence[Mapping[str, Any]],
                   default_depth: int = 10) -> dict[str, Any]:
    """The publisher profile for replaying a topic recorded with these offers.

    Offering reliable and transient-local is compatible with every subscriber, so the player
    offers the strongest policy any recorded publisher offered; ``unknown`` or
    ``system_default`` history becomes keep-last(``default_depth``) like ``ros2 bag play``.

    Parameters
    ----------
    profiles : list of dict
    default_depth : int

    Returns
    -------
    dict
    """
    result = dict(DEFAULT_PROFILE)
    result['depth'] = default_depth
    offers = [normalize_profile(p) for p in profiles]
    if not offers:
        return result
    result['reliability'] = (
        'reliable' if any(p['reliability'] == 'reliable' for p in offers) else 'best_effort')
    result['durability'] = (
        'transient_local' if any(p['durability'] == 'transient_local' for p in offers)
        else 'volatile')
    histories = {p['history'] for p in offers}
    if histories == {'keep_all'}:
        result['history'] = 'keep_all'
    depths = [p['depth'] for p in offers if p['history'] == 'keep_last' and p['depth'] > 0]
    result['depth'] = max(depths) if depths else default_depth
    return result
