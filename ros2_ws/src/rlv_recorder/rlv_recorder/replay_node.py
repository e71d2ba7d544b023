"""rlv_replay: republish a recorded bag with its recorded timing and QoS.

Usage (scripts/replay.sh)::

    python -m rlv_recorder.replay_node BAG [--rate R | --as-fast-as-possible] [--clock]
        [--skip-damaged] [--topics T ...] [--exclude T ...] [--loop] [--start-offset S]
        [--remap OLD:=NEW ...] [--namespace NS ...] [--sync TOPIC ...]
        [--wait-for-subscribers N] [--expect-subscribers TOPIC=N ...] [--delay S]
        [--ros-args ...]

- Timing: a message recorded at log time t is published at ``start + (t - t0) / R``
  (t0 = first replayed log time); ``--rate 0`` / ``--as-fast-as-possible`` does not wait.
- QoS: each topic's publisher uses the reliability and durability every recorded publisher
  offered (``offered_qos_profiles``, adapted as rosbag2 does) and the deepest recorded depth.
- ``--clock``: the player publishes /clock (best effort, as rlv_common.qos) with the log time
  each time playback time advances to a new log time, instead of the recorded /clock: one
  clock per replayed step, also when ``--topics`` leaves the recorded /clock out, and
  consistent with ``--start-offset`` and ``--loop``. The player says so at start and counts
  its own clock messages apart in the final line.
- The bag is checked before anything is published (CRCs, `core.bag_reader`): a damaged bag is
  one line naming the file and the damaged chunk, exit 2; ``--skip-damaged`` replays the
  intact chunks (a warning says what is skipped).
- ``--namespace NS`` (repeatable): every topic is published under each namespace
  (identical inputs to several consumers); ``--remap OLD:=NEW`` renames a topic first.
- ``--sync TOPIC`` (repeatable, lockstep replay): after the messages of log time t, wait
  until every sync topic has delivered a message stamped later than t (the next-step output
  of a reactive node, docs/architecture.md), so that a slow consumer never loses an input;
  ``--sync-on T ...`` restricts the wait to log times that hold one of the recorded topics T
  (e.g. the state topics: a lone guidance value of the step after the last state has no
  answer).
  ``--sync-timeout`` ends the replay with a message naming the silent topic.
- ``--wait-for-subscribers N`` / ``--expect-subscribers TOPIC=N``: before the first message,
  wait until every publisher (or each namespaced publisher of TOPIC) has that many
  subscriptions, so that no consumer joins after the first step (a volatile topic would not
  give it again).

Exit status: 0 done, 2 unusable or damaged bag or bad arguments (message says which topic
or why), 4 sync timeout, 130 SIGINT (Ctrl-C), 143 SIGTERM (no traceback).
"""
import os
import signal
import sys
import time

from rlv_common import cli_args


def _exit_during_start_up(signum, _frame):
    sys.stderr.write(f'replay: interrupted ({signal.Signals(signum).name}) during start-up\n')
    os._exit(128 + signum)


if __name__ == '__main__':
    # Before the slow imports below: a signal while rclpy loads exits 130/143 too (nothing to
    # clean up yet); `install_signal_handlers` takes over once the player can shut down.
    signal.signal(signal.SIGINT, _exit_during_start_up)
    signal.signal(signal.SIGTERM, _exit_during_start_up)

import rclpy  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rlv_common import qos as graph_qos  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from .core import bag_reader, qos_yaml, replay_plan, stamps  # noqa: E402
from .recorder_node import message_class  # noqa: E402

NODE_NAME = 'rlv_replay'
# The replay's publishers keep at least the graph's history (rlv_common.qos.DATA_DEPTH):
# a sample DDS drops on the way (a full shared-memory port while the recorder is
# descheduled) comes back from the publisher's history only if it is still there when the
# reader asks; with depth 100 a replay at --rate 4 lost one reliable sample in a loaded test
# run (docs/recording.md).
MIN_DEPTH = graph_qos.DATA_DEPTH


class SyncTimeout(RuntimeError):
    """A ``--sync`` topic did not answer in time."""


class Interrupted(BaseException):
    """SIGINT or SIGTERM arrived; ``code`` is the exit status (128 + signal number)."""

    def __init__(self, signum):
        super().__init__(signal.Signals(signum).name)
        self.code = 128 + signum


_received_signal = []  # the first SIGINT/SIGTERM, until `check_interrupted` raises it


def _note_signal(signum, _frame):
    # Raising here would unwind from wherever the main thread is, even half-way through an
    # rclpy Task's constructor (its destructor then fails with a traceback): note the signal
    # and let the loops raise it at their next check. The first signal decides the status.
    if not _received_signal:
        _received_signal.append(signum)


def check_interrupted():
    """Raise `Interrupted` if SIGINT/SIGTERM arrived (called by every loop of the replay)."""
    if _received_signal:
        raise Interrupted(_received_signal[0])


def install_signal_handlers():
    """SIGINT/SIGTERM end the replay with `Interrupted` at the next check of a loop (rclpy's own
    handlers are off, so the context stays valid until our shutdown and no publish fails
    mid-way)."""
    signal.signal(signal.SIGINT, _note_signal)
    signal.signal(signal.SIGTERM, _note_signal)


def qos_from_offers(offers, depth_floor=MIN_DEPTH):
    """Publisher QoS from the recorded offers (reliability/durability adapted, deepest depth)."""
    adapted = qos_yaml.adapt_offers(offers)
    if not offers:
        # No recorded offer (the recorder never saw the publisher's QoS): offer the strongest
        # policy, reliable + transient-local, which every subscriber's request is compatible with
        # (a volatile offer is refused by the graph's transient-local subscriptions).
        adapted['durability'] = DurabilityPolicy.TRANSIENT_LOCAL.value
        adapted['reliability'] = ReliabilityPolicy.RELIABLE.value
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=max(adapted['depth'], depth_floor),
        reliability=ReliabilityPolicy(adapted['reliability']),
        durability=DurabilityPolicy(adapted['durability']))


class Player(Node):
    """Publishers for the replayed topics and subscriptions for the sync topics."""

    def __init__(self, reader, topics, remaps, namespaces, own_clock, sync_topics):
        super().__init__(NODE_NAME)
        self.publishers_by_topic = {}
        for topic in topics:
            info = reader.topics[topic]
            cls = message_class(info.type)
            qos = qos_from_offers(info.qos_profiles)
            self.publishers_by_topic[topic] = [
                self.create_publisher(cls, replay_plan.output_name(topic, remaps, ns), qos)
                for ns in (namespaces or [''])]
        self.clock_pub = None
        if own_clock:
            self.clock_pub = self.create_publisher(Clock, '/clock', QoSProfile(
                history=HistoryPolicy.KEEP_LAST, depth=1,
                reliability=ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.VOLATILE))
            self._clock_cls = Clock
        self.sync_stamps = {}
        for topic in sync_topics or ():
            self.sync_stamps[topic] = None
            self.create_subscription(
                _any_type(self, topic), topic,
                lambda data, topic=topic: self._on_sync(topic, data),
                QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.VOLATILE), raw=True)
        self.published = 0
        self.clocks_published = 0

    def _on_sync(self, topic, data):
        try:
            stamp = stamps.leading_stamp_ns(data)
        except stamps.StampError:
            return
        latest = self.sync_stamps[topic]
        if latest is None or stamp > latest:
            self.sync_stamps[topic] = stamp

    def publish_clock(self, log_time_ns):
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(int(log_time_ns), 1_000_000_000)
        self.clock_pub.publish(msg)
        self.clocks_published += 1

    def publish(self, topic, data):
        for pub in self.publishers_by_topic[topic]:
            pub.publish(data)
            self.published += 1


def _any_type(node, topic):
    """The message class of a sync topic: from the graph, else Vector3Stamped (contract)."""
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        for name, types in node.get_topic_names_and_types():
            if name == topic and types:
                return message_class(types[0])
        check_interrupted()
        time.sleep(0.05)
    # Lazy: geometry_msgs takes 0.6 s to import, which --help and the bag checks (exit 2)
    # need not wait for.
    from geometry_msgs.msg import Vector3Stamped  # noqa: PLC0415
    return Vector3Stamped


def wait_for_sync(executor, player, log_time_ns, timeout_s):
    """Spin until every sync topic delivered a stamp > log_time_ns; SyncTimeout otherwise."""
    deadline = time.monotonic() + timeout_s
    while True:
        late = [t for t, s in player.sync_stamps.items() if s is None or s <= log_time_ns]
        if not late:
            return
        check_interrupted()
        if time.monotonic() > deadline:
            raise SyncTimeout(
                f'no message stamped after {log_time_ns / 1e9:.3f} s on {", ".join(late)} '
                f'within {timeout_s} s (is the consumer running?)')
        executor.spin_once(timeout_sec=0.01)


def play(reader, player, executor, args, topics):
    """Publish the bag once with the recorded timing; returns the last log time played."""
    start_ns = reader.start_time + int(round(args.start_offset * 1e9))
    wall_start = None
    first = None
    group_time = None
    group_syncs = False  # does the group hold a --sync-on topic (i.e. expect an answer)?
    sync_on = set(args.sync_on or topics)
    progress = Progress(reader, start_ns, quiet=args.quiet)
    for message in reader.messages(topics=topics, start_time=start_ns):
        check_interrupted()
        if first is None:
            # The schedule starts at the first message (not before the bag's first read).
            first, wall_start = message.log_time, time.monotonic_ns()
        if message.log_time != group_time:
            progress.show(message.log_time, player.published)
            if group_syncs and player.sync_stamps:
                wait_for_sync(executor, player, group_time, args.sync_timeout)
            group_time = message.log_time
            group_syncs = False
            due = wall_start + replay_plan.due_offset_ns(message.log_time, first, args.rate)
            delay = (due - time.monotonic_ns()) / 1e9
            if delay > 0:
                time.sleep(delay)
            if player.clock_pub is not None:
                player.publish_clock(message.log_time)
            if not player.sync_stamps:
                executor.spin_once(timeout_sec=0)
        group_syncs = group_syncs or message.topic in sync_on
        player.publish(message.topic, message.data)
    if group_syncs and player.sync_stamps:
        wait_for_sync(executor, player, group_time, args.sync_timeout)
    if group_time is not None:
        progress.show(group_time, player.published, final=True)
    return group_time


class Progress:
    """``replay: t = 12.30 s of 500.00 s (2.5 %), 5421 messages`` on stderr, every 2 s."""

    PERIOD_S = 2.0

    def __init__(self, reader, start_ns, quiet=False):
        self.start_ns = start_ns
        self.span_ns = max((reader.end_time or start_ns) - start_ns, 1)
        self.end_s = (reader.end_time or start_ns) / 1e9
        self.quiet = quiet
        self._last = time.monotonic()

    def show(self, log_time_ns, published, final=False):
        now = time.monotonic()
        if self.quiet or (not final and now - self._last < self.PERIOD_S):
            return
        self._last = now
        done = min(max((log_time_ns - self.start_ns) / self.span_ns, 0.0), 1.0)
        print(f'replay: t = {log_time_ns / 1e9:.2f} s of {self.end_s:.2f} s '
              f'({100.0 * done:.1f} %), {published} messages', file=sys.stderr, flush=True)


def build_parser():
    parser = cli_args.ArgumentParser(prog='scripts/replay.sh',
                                     description='Replay a rosbag2 MCAP bag.')
    parser.add_argument('bag')
    parser.add_argument('--rate', type=float, default=1.0,
                        help='playback rate factor (0: as fast as possible)')
    parser.add_argument('--as-fast-as-possible', action='store_true')
    parser.add_argument('--clock', action='store_true',
                        help='publish /clock with the playback log time, one per replayed '
                        'step, instead of the recorded /clock')
    parser.add_argument('--skip-damaged', action='store_true',
                        help='replay the intact chunks of a damaged bag')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC')
    parser.add_argument('--exclude', nargs='+', metavar='TOPIC', default=[])
    parser.add_argument('--loop', action='store_true')
    parser.add_argument('--start-offset', type=float, default=0.0, metavar='S')
    parser.add_argument('--remap', nargs='+', default=[], metavar='OLD:=NEW')
    parser.add_argument('--namespace', nargs='+', default=[], metavar='NS')
    parser.add_argument('--sync', nargs='+', default=[], metavar='TOPIC')
    parser.add_argument('--sync-on', nargs='+', metavar='TOPIC',
                        help='wait for the sync topics only after log times holding one of '
                        'these recorded topics (default: any)')
    parser.add_argument('--sync-timeout', type=float, default=10.0, metavar='S')
    parser.add_argument('--wait-for-subscribers', type=int, default=0, metavar='N',
                        help='before playing, wait until every publisher has N subscriptions')
    parser.add_argument('--expect-subscribers', nargs='+', default=[], metavar='TOPIC=N',
                        help='before playing, wait until each namespaced publisher of the '
                        'recorded TOPIC has N subscriptions (overrides --wait-for-subscribers '
                        'for that topic)')
    parser.add_argument('--wait-timeout', type=float, default=20.0, metavar='S')
    parser.add_argument('--delay', type=float, default=0.0, metavar='S')
    parser.add_argument('--ack-timeout', type=float, default=10.0, metavar='S',
                        help='at the end, wait up to S s for reliable subscribers to '
                        'acknowledge the last messages')
    parser.add_argument('--quiet', action='store_true',
                        help='no progress lines (replay: t = ... of ..., every 2 s on stderr)')
    return parser


def _wait_subscribers(executor, player, count, timeout_s, expected=None):
    """Spin until every publisher has ``count`` subscriptions, or for the recorded topics of
    ``expected`` (topic -> count) that many on each of its (namespaced) publishers."""
    deadline = time.monotonic() + timeout_s
    wanted = [(p, (expected or {}).get(topic, count))
              for topic, group in player.publishers_by_topic.items() for p in group]

    def short():
        return sorted(f'{p.topic_name} ({p.get_subscription_count()} of {n})'
                      for p, n in wanted if p.get_subscription_count() < n)
    while short():
        check_interrupted()
        if time.monotonic() > deadline:
            raise SyncTimeout(f'too few subscribers after {timeout_s} s on '
                              f'{", ".join(short())}')
        executor.spin_once(timeout_sec=0.05)


def parse_expected_subscribers(items, topics):
    """``TOPIC=N`` words of ``--expect-subscribers`` -> {topic: N}; ValueError naming a bad one."""
    expected = {}
    for item in items or ():
        topic, sep, count = item.rpartition('=')
        if not sep or not count.isdigit():
            raise ValueError(f'--expect-subscribers {item!r}: expected TOPIC=N')
        if topic not in topics:
            raise ValueError(f'--expect-subscribers {item!r}: {topic} is not replayed')
        expected[topic] = int(count)
    return expected


def prepare(args):
    """Open the bag and resolve the topic plan; raises BagError/ValueError with a message."""
    if args.rate < 0:
        raise ValueError(f'--rate {args.rate} must be >= 0')
    if args.as_fast_as_possible:
        args.rate = 0.0
    remaps = replay_plan.parse_remaps(args.remap)
    namespaces = [replay_plan.normalise_namespace(ns) for ns in args.namespace]
    reader = bag_reader.BagReader(args.bag, skip_damaged=args.skip_damaged)
    topics = replay_plan.select_topics(args.bag, reader.topics, args.topics, args.exclude,
                                       own_clock=args.clock)
    if not topics:
        raise ValueError(f'nothing to replay from {args.bag}: no topic selected')
    if reader.message_count == 0:
        raise ValueError(f'bag {args.bag} holds no messages')
    return reader, topics, remaps, namespaces


def main(argv=None):
    argv, ros_args = cli_args.split_ros_args(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    install_signal_handlers()
    try:
        return run(args, ros_args)
    except Interrupted as stop:
        print(f'replay: interrupted ({stop})', file=sys.stderr, flush=True)
        return stop.code


def _announce(args, reader, topics):
    if reader.status != 'complete':
        rec = reader.recovery
        print(f'replay: warning: {rec["error"]}; replaying the {reader.message_count} '
              'messages of the intact chunks (--skip-damaged)', file=sys.stderr)
    if args.clock and replay_plan.CLOCK_TOPIC in reader.topics:
        print(f'replay: --clock: publishing /clock from the playback log time, one per '
              f'replayed step, instead of the {reader.topics["/clock"].count} recorded /clock '
              'messages', flush=True)


def run(args, ros_args):
    """Open, check and replay; returns the exit status (`Interrupted` passes through)."""
    try:
        reader, topics, remaps, namespaces = prepare(args)
        expected = parse_expected_subscribers(args.expect_subscribers, topics)
    except (bag_reader.BagError, ValueError) as exc:
        print(f'replay: error: {exc}', file=sys.stderr)
        return 2
    _announce(args, reader, topics)
    rclpy.init(args=['rlv_replay'] + ros_args,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    executor = EventsExecutor()
    player = None
    code = 0
    try:
        player = Player(reader, topics, remaps, namespaces, args.clock, args.sync)
        executor.add_node(player)
        if args.wait_for_subscribers or expected:
            _wait_subscribers(executor, player, args.wait_for_subscribers, args.wait_timeout,
                              expected)
        if args.delay > 0:
            time.sleep(args.delay)
            check_interrupted()
        print(f'replay: playing {len(topics)} topics from {args.bag}', flush=True)
        while True:
            play(reader, player, executor, args, topics)
            if not args.loop:
                break
            check_interrupted()
        # Reliable publishers: let the subscribers take the tail before the node goes.
        for group in player.publishers_by_topic.values():
            for pub in group:
                pub.wait_for_all_acked(Duration(seconds=args.ack_timeout))
        check_interrupted()
        clock = f' and {player.clocks_published} /clock messages of its own (--clock)' \
            if player.clock_pub is not None else ''
        print(f'replay: published {player.published} messages from {args.bag}{clock}',
              flush=True)
    except SyncTimeout as exc:
        print(f'replay: error: {exc}', file=sys.stderr)
        code = 4
    except bag_reader.BagError as exc:
        print(f'replay: error: {exc}', file=sys.stderr)
        code = 2
    finally:
        if player is not None:
            executor.remove_node(player)
            player.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
