"""Pure pieces of replay: topic selection, renaming (remap, namespace) and the time schedule.

Kept free of ROS so that the rules are unit-tested directly:

- selection: ``--topics`` (all must exist, else `MissingTopicsError` naming them) minus
  ``--exclude``; ``--clock`` drops the recorded /clock (the player publishes its own);
- renaming: an exact ``OLD:=NEW`` remap first, then ``--namespace NS`` prefixes absolute names
  (``/seso`` + ``/rlv/state/attitude`` -> ``/seso/rlv/state/attitude``);
- schedule: message with log time t is due at ``wall_start + (t - t0) / rate`` (rate > 0);
  ``rate = 0`` means as fast as possible (or paced by ``--sync`` topics).
"""
from .bag_reader import MissingTopicsError

CLOCK_TOPIC = '/clock'


def parse_remaps(items):
    """``['OLD:=NEW', ...]`` -> ``{OLD: NEW}``; ValueError naming a malformed item."""
    remaps = {}
    for item in items or ():
        old, sep, new = item.partition(':=')
        if not sep or not old or not new:
            raise ValueError(f'remap {item!r} is not of the form OLD:=NEW')
        remaps[_absolute(old)] = _absolute(new)
    return remaps


def _absolute(name):
    return name if name.startswith('/') else '/' + name


def normalise_namespace(namespace):
    """'' or an absolute namespace without a trailing slash; ValueError if malformed."""
    if not namespace:
        return ''
    namespace = _absolute(namespace).rstrip('/')
    if not namespace or any(not part for part in namespace.split('/')[1:]):
        raise ValueError(f'namespace {namespace!r} is malformed')
    return namespace


def output_name(topic, remaps=None, namespace=''):
    """The name a recorded topic is published under."""
    name = (remaps or {}).get(topic, topic)
    namespace = normalise_namespace(namespace)
    return namespace + name if namespace else name


def select_topics(bag_path, available, include=None, exclude=None, own_clock=False):
    """Recorded topics to replay, in sorted order (see module docstring)."""
    available = set(available)
    if include:
        missing = [t for t in include if t not in available]
        if missing:
            raise MissingTopicsError(bag_path, missing, available)
        chosen = set(include)
    else:
        chosen = set(available)
    chosen -= set(exclude or ())
    if own_clock:
        chosen.discard(CLOCK_TOPIC)
    return sorted(chosen)


def due_offset_ns(log_time_ns, first_log_time_ns, rate):
    """Wall-time offset [ns] after the playback start at which a message is due."""
    if rate < 0:
        raise ValueError(f'rate {rate} must be >= 0')
    if rate == 0:
        return 0
    return int((log_time_ns - first_log_time_ns) / rate)
