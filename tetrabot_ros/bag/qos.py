"""
QoS profiles as rosbag2 stores them, as plain dicts (no rclpy).

A profile is the mapping rosbag2_storage's ``Rosbag2QoS`` YAML encoding writes
(metadata version 9): ``history``, ``depth``, ``reliability``, ``durability``,
``deadline``, ``lifespan``, ``liveliness``, ``liveliness_lease_duration``,
``avoid_ros_namespace_conventions``; policies as rmw's lower-case names
(``keep_last``, ``reliable``, ...), durations as ``{sec, nsec}`` with rmw's
infinite value ``{sec: 9223372036, nsec: 854775807}``. Version 8 and older
wrote policies as the rmw enum integers; :func:`normalize_profile` reads both.

The channel metadata key ``offered_qos_profiles`` holds the YAML text of a list of
profiles (:func:`dump_profiles`); metadata.yaml v9 holds the list itself.
"""

import yaml

# rmw enum order: the index is the value version 8 metadata stores.
HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
LIVELINESS = ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
              'best_available')
INFINITE_NS = 2 ** 63 - 1  # RMW_DURATION_INFINITE
DEFAULT_DEPTH = 10  # rosbag2's default history depth (rmw_qos_profile_default)
_POLICIES = {'history': HISTORY, 'reliability': RELIABILITY, 'durability': DURABILITY,
             'liveliness': LIVELINESS}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
# What Foxy-era rmw implementations reported for "infinite" (see rosbag2_storage qos.cpp).
_LEGACY_INFINITE = {(0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF),
                    (INFINITE_NS // 10**9, INFINITE_NS % 10**9)}


def time_dict(nanoseconds):
    """Duration in ns as rosbag2's ``{sec, nsec}`` (rmw_time_t)."""
    nanoseconds = int(nanoseconds)
    return {'sec': nanoseconds // 10**9, 'nsec': nanoseconds % 10**9}


def duration_ns(value):
    """Nanoseconds of a ``{sec, nsec}`` mapping; the legacy infinite values give INFINITE_NS."""
    sec, nsec = int(value.get('sec', 0)), int(value.get('nsec', 0))
    if (sec, nsec) in _LEGACY_INFINITE or sec * 10**9 + nsec >= INFINITE_NS:
        return INFINITE_NS
    return sec * 10**9 + nsec


def qos_profile(history='keep_last', depth=DEFAULT_DEPTH, reliability='reliable',
                durability='volatile', deadline_ns=0, lifespan_ns=0,
                liveliness='system_default', liveliness_lease_duration_ns=0,
                avoid_ros_namespace_conventions=False):
    """Build a profile dict; defaults are rmw_qos_profile_default (rosbag2's default offer)."""
    return normalize_profile({
        'history': history, 'depth': depth, 'reliability': reliability,
        'durability': durability, 'deadline': time_dict(deadline_ns),
        'lifespan': time_dict(lifespan_ns), 'liveliness': liveliness,
        'liveliness_lease_duration': time_dict(liveliness_lease_duration_ns),
        'avoid_ros_namespace_conventions': avoid_ros_namespace_conventions})


def _policy(name, value):
    names = _POLICIES[name]
    if isinstance(value, bool):
        raise ValueError(f'QoS {name} must be a name or rmw enum value, not {value!r}')
    if isinstance(value, int):
        return names[value] if 0 <= value < len(names) else 'unknown'
    value = str(value).strip().lower()
    if value not in names:
        raise ValueError(f'unknown QoS {name} {value!r}; expected one of {", ".join(names)}')
    return value


def normalize_profile(profile):
    """Return a complete v9 profile from a v8 (integers) or v9 (names) mapping."""
    out = {
        'history': _policy('history', profile.get('history', 'keep_last')),
        'depth': int(profile.get('depth', DEFAULT_DEPTH)),
        'reliability': _policy('reliability', profile.get('reliability', 'reliable')),
        'durability': _policy('durability', profile.get('durability', 'volatile')),
    }
    for key in _DURATIONS[:2]:
        out[key] = time_dict(duration_ns(profile.get(key) or {}))
    out['liveliness'] = _policy('liveliness', profile.get('liveliness', 'system_default'))
    out['liveliness_lease_duration'] = time_dict(
        duration_ns(profile.get('liveliness_lease_duration') or {}))
    out['avoid_ros_namespace_conventions'] = bool(
        profile.get('avoid_ros_namespace_conventions', False))
    return out


def dump_profiles(profiles):
    """YAML text of a list of profiles, the value of the ``offered_qos_profiles`` channel key."""
    profiles = [normalize_profile(p) for p in profiles]
    if not profiles:
        return ''
    return yaml.safe_dump(profiles, sort_keys=False, default_flow_style=False).rstrip('\n')


def load_profiles(value):
    """Profiles from the channel-metadata YAML text or a metadata.yaml list ('' gives [])."""
    if value is None or value == '':
        return []
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as err:
            raise ValueError(f'offered_qos_profiles is not YAML: {err}') from None
    if not value:
        return []
    if not isinstance(value, list) or not all(isinstance(p, dict) for p in value):
        raise ValueError(f'offered_qos_profiles must be a list of mappings, got {value!r}')
    return [normalize_profile(p) for p in value]


def adapt_request_to_offers(offers):
    """
    Return the QoS a recorder subscribes with, as rosbag2's ``adapt_request_to_offers``.

    Reliable only if every publisher offers reliable, transient local only if every
    publisher does (so latched messages are received); the other policies are left
    at their defaults, which match any offer.
    """
    offers = [normalize_profile(p) for p in offers]
    request = qos_profile()
    if offers and any(p['reliability'] != 'reliable' for p in offers):
        request['reliability'] = 'best_effort'
    if offers and all(p['durability'] == 'transient_local' for p in offers):
        request['durability'] = 'transient_local'
    return request


def _compatibility_key(profile):
    return (profile['reliability'], profile['durability'], duration_ns(profile['deadline']),
            profile['liveliness'], duration_ns(profile['liveliness_lease_duration']))


def adapt_offer_to_recorded_offers(offers):
    """
    Return the QoS a player publishes with (rosbag2's ``adapt_offer_to_recorded_offers``).

    If all recorded publishers offered the same policies (history and lifespan
    aside), that profile with the default history (keep last 10); otherwise, or
    with nothing recorded, the default profile. The second value says whether the
    recorded offers disagreed.
    """
    offers = [normalize_profile(p) for p in offers]
    if not offers:
        return qos_profile(), False
    if len({_compatibility_key(p) for p in offers}) > 1:
        return qos_profile(), True
    result = dict(offers[0])
    result['history'], result['depth'] = 'keep_last', DEFAULT_DEPTH
    return result, False


_OVERRIDE_KEYS = ('history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
                  'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions')


def load_overrides(path):
    """
    Read a ``--qos-profile-overrides-path`` file: ``{topic: profile}`` as rosbag2 reads it.

    The YAML maps topic names to profiles with the keys of a profile (policies by
    their short names, ``depth``, durations as ``{sec, nsec}``); a key left out takes
    rmw's default, and ``keep_last`` needs a ``depth`` (as rclpy's QoSProfile). An
    error is a ValueError ``FILE:LINE: what to fix``.
    """
    try:
        with open(path, encoding='utf-8') as stream:
            root = yaml.compose(stream)
    except OSError as err:
        raise ValueError(f'{path}: cannot read the QoS overrides: {err.strerror or err}') \
            from None
    except yaml.YAMLError as err:
        mark = getattr(err, 'problem_mark', None)
        line = f':{mark.line + 1}' if mark is not None else ''
        raise ValueError(f'{path}{line}: not YAML: {getattr(err, "problem", err)}') from None

    def fail(node, text):
        raise ValueError(f'{path}:{node.start_mark.line + 1}: {text}')

    def scalar(node):
        if not isinstance(node, yaml.ScalarNode):
            fail(node, 'expected a single value')
        return yaml.safe_load(yaml.serialize(node))

    if root is None:
        return {}
    if not isinstance(root, yaml.MappingNode):
        fail(root, 'expected a mapping of topic names to QoS profiles')
    overrides = {}
    for key_node, profile_node in root.value:
        topic = scalar(key_node)
        if not isinstance(topic, str) or not topic:
            fail(key_node, f'{topic!r} is not a topic name')
        if not isinstance(profile_node, yaml.MappingNode):
            fail(profile_node, f'the profile of {topic} must be a mapping of QoS policies')
        profile = {}
        for policy_node, value_node in profile_node.value:
            policy = scalar(policy_node)
            if policy not in _OVERRIDE_KEYS:
                fail(policy_node, f'unexpected key {policy!r} for the QoS profile of {topic}; '
                     f'expected {", ".join(_OVERRIDE_KEYS)}')
            if policy in _DURATIONS:
                if not isinstance(value_node, yaml.MappingNode):
                    fail(value_node, f'{policy} must be a mapping {{sec: S, nsec: NS}}')
                value = {scalar(k): scalar(v) for k, v in value_node.value}
                if set(value) != {'sec', 'nsec'} or not all(
                        isinstance(v, int) and not isinstance(v, bool) and v >= 0
                        for v in value.values()):
                    fail(value_node, f'{policy} must have exactly sec and nsec, both integers '
                         f'>= 0, not {value!r}')
            else:
                value = scalar(value_node)
                if policy == 'depth' and (not isinstance(value, int) or isinstance(value, bool)
                                          or value < 0):
                    fail(value_node, f'depth must be an integer >= 0, not {value!r}')
                elif policy == 'avoid_ros_namespace_conventions' and not isinstance(value, bool):
                    fail(value_node, f'{policy} must be true or false, not {value!r}')
                elif policy in _POLICIES:
                    if not isinstance(value, str):
                        fail(value_node, f'{policy} must be a policy name, not {value!r}')
                    try:
                        value = _policy(policy, value)
                    except ValueError as err:
                        fail(value_node, str(err))
            profile[policy] = value
        if profile.get('history', 'keep_last') == 'keep_last' and 'depth' not in profile:
            fail(profile_node, f'the profile of {topic} keeps the last messages (keep_last, '
                 'the default history) but gives no depth')
        overrides[topic] = normalize_profile(profile)
    return overrides
