"""QoS profiles as rosbag2 stores them: ``offered_qos_profiles`` YAML (metadata version 8).

rosbag2 records, per topic, the QoS of every publisher it saw as a YAML list of dicts::

    - history: 1
      depth: 100
      reliability: 1
      durability: 1
      deadline: {sec: 0, nsec: 0}
      lifespan: {sec: 0, nsec: 0}
      liveliness: 1
      liveliness_lease_duration: {sec: 0, nsec: 0}
      avoid_ros_namespace_conventions: false

Metadata version <= 8 stores the policies as rmw enum integers (version 9, Jazzy's own
writer, as lower-case names). We write version 8 integers: Jazzy reads both, and the MCAP
storage plugin parses channel QoS as version 8 whenever the file's ``rosbag2`` metadata
record is absent, which is the case for a file cut short by a crash. The parser here
accepts both forms. Durations are ``{sec, nsec}``; rmw's infinite duration is
``{sec: 9223372036, nsec: 854775807}``.
"""
import yaml

HISTORY = {'system_default': 0, 'keep_last': 1, 'keep_all': 2, 'unknown': 3}
RELIABILITY = {'system_default': 0, 'reliable': 1, 'best_effort': 2, 'unknown': 3,
               'best_available': 4}
DURABILITY = {'system_default': 0, 'transient_local': 1, 'volatile': 2, 'unknown': 3,
              'best_available': 4}
LIVELINESS = {'system_default': 0, 'automatic': 1, 'manual_by_node': 2, 'manual_by_topic': 3,
              'unknown': 4, 'best_available': 5}
_POLICIES = {'history': HISTORY, 'reliability': RELIABILITY, 'durability': DURABILITY,
             'liveliness': LIVELINESS}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
NS_PER_S = 1_000_000_000


class QosYamlError(ValueError):
    """An ``offered_qos_profiles`` string that is not a list of rosbag2 QoS dicts."""


def duration_dict(nanoseconds):
    """``{sec, nsec}`` of a duration given in integer nanoseconds."""
    sec, nsec = divmod(int(nanoseconds), NS_PER_S)
    return {'sec': sec, 'nsec': nsec}


def duration_ns(value):
    """Integer nanoseconds of a ``{sec, nsec}`` dict."""
    return int(value.get('sec', 0)) * NS_PER_S + int(value.get('nsec', 0))


def make_profile(history=1, depth=10, reliability=1, durability=2, liveliness=1,
                 deadline_ns=0, lifespan_ns=0, lease_ns=0, avoid_ros_namespace_conventions=False):
    """One QoS dict in rosbag2's layout (policies as rmw enum integers)."""
    return {
        'history': int(history), 'depth': int(depth), 'reliability': int(reliability),
        'durability': int(durability), 'deadline': duration_dict(deadline_ns),
        'lifespan': duration_dict(lifespan_ns), 'liveliness': int(liveliness),
        'liveliness_lease_duration': duration_dict(lease_ns),
        'avoid_ros_namespace_conventions': bool(avoid_ros_namespace_conventions),
    }


def dump_profiles(profiles):
    """YAML string of a list of QoS dicts ('' for none, as rosbag2 writes)."""
    if not profiles:
        return ''
    return yaml.safe_dump(list(profiles), default_flow_style=False, sort_keys=False).strip()


def _policy_value(key, value):
    if isinstance(value, bool) or not isinstance(value, (int, str)):
        raise QosYamlError(f'QoS policy {key} = {value!r} is neither an integer nor a name')
    if isinstance(value, int):
        return value
    try:
        return _POLICIES[key][value.lower()]
    except KeyError:
        raise QosYamlError(f'unknown QoS {key} {value!r}') from None


def parse_profiles(text):
    """List of normalised QoS dicts (integer policies) from an ``offered_qos_profiles`` value.

    Accepts the YAML string (version <= 8) or an already parsed list (version 9).
    """
    if text in ('', None):
        return []
    try:
        items = yaml.safe_load(text) if isinstance(text, str) else text
    except yaml.YAMLError as exc:
        raise QosYamlError(f'offered_qos_profiles is not YAML: {exc}') from None
    if not isinstance(items, list) or not all(isinstance(i, dict) for i in items):
        raise QosYamlError(f'offered_qos_profiles is not a list of dicts: {items!r}')
    profiles = []
    for item in items:
        profile = make_profile()
        for key in _POLICIES:
            if key in item:
                profile[key] = _policy_value(key, item[key])
        if 'depth' in item:
            profile['depth'] = int(item['depth'])
        for key in _DURATIONS:
            if isinstance(item.get(key), dict):
                profile[key] = duration_dict(duration_ns(item[key]))
        profile['avoid_ros_namespace_conventions'] = bool(
            item.get('avoid_ros_namespace_conventions', False))
        profiles.append(profile)
    return profiles


def adapt_offers(profiles):
    """The single QoS to publish or subscribe with, given the recorded publishers' offers.

    As rosbag2's ``adapt_request_to_offers``: reliable only if every offer is reliable,
    transient-local only if every offer is; history keep-last with the deepest offered depth.
    Returns a default (reliable, volatile, depth 10) profile when there is no offer.
    """
    if not profiles:
        return make_profile()
    reliable = all(p['reliability'] == RELIABILITY['reliable'] for p in profiles)
    transient = all(p['durability'] == DURABILITY['transient_local'] for p in profiles)
    return make_profile(
        history=HISTORY['keep_last'],
        depth=max(max(p['depth'] for p in profiles), 1),
        reliability=RELIABILITY['reliable'] if reliable else RELIABILITY['best_effort'],
        durability=DURABILITY['transient_local'] if transient else DURABILITY['volatile'])
