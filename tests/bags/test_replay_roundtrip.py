"""Replay as a real process: record -> replay -> record is identical; renaming, filters,
/clock, timing by log time, signals, and clear errors for bad, damaged or incomplete input.

No fixed sleeps: the publisher and the replay exit only once their reliable subscribers
acknowledged every message, and every wait has a generous outer timeout.
"""
import json
import os
import shutil
import signal

import pytest
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from rlv_common import qos as graph_qos
from rlv_recorder.core import bag_reader
from rlv_recorder.replay_node import qos_from_offers
from ros_helpers import ProcessGroup, python_module
from test_recorder_processes import (
    EVENT_TIMEOUT_S,
    LOSSLESS_QOS,
    run_publisher,
    start_recorder,
    wait_until,
)

pytestmark = pytest.mark.integration

STEPS = 300


@pytest.fixture(scope='module')
def original(tmp_path_factory):
    """A recorded synthetic run (3 s of simulated time, every contract topic)."""
    tmp_path = tmp_path_factory.mktemp('original')
    domain = (os.getpid() * 7) % 90 + 1  # a domain of its own, away from the fixture's block
    env = dict(os.environ, ROS_DOMAIN_ID=str((domain + 50) % 100 + 1))
    with ProcessGroup(env=env) as group:
        recorder = start_recorder(group, tmp_path / 'bag')
        publisher, counts = run_publisher(group, tmp_path, STEPS, 300, extra=LOSSLESS_QOS)
        assert group.wait(publisher, EVENT_TIMEOUT_S) == 0, group.logs()
        group.interrupt(recorder)
        assert group.wait(recorder, EVENT_TIMEOUT_S) == 0, group.logs()
    published = json.loads(counts.read_text())
    reader = bag_reader.BagReader(tmp_path / 'bag')
    assert {n: i.count for n, i in reader.topics.items()} == published
    return tmp_path / 'bag'


def replay_and_record(tmp_path, bag, replay_args, record_args=(), name='copy'):
    target = tmp_path / name
    with ProcessGroup() as group:
        recorder = start_recorder(group, target, *record_args)
        replay = group.start('replay', python_module(
            'rlv_recorder.replay_node', bag, '--wait-for-subscribers', 1, *replay_args))
        assert group.wait(replay, EVENT_TIMEOUT_S) == 0, group.logs()
        group.interrupt(recorder)
        assert group.wait(recorder, EVENT_TIMEOUT_S) == 0, group.logs()
    return bag_reader.BagReader(target)


def per_topic(reader, topic):
    return [m.data for m in reader.messages([topic])]


def test_record_replay_record_is_identical(tmp_path, ros_domain_id, original):
    first = bag_reader.BagReader(original)
    second = replay_and_record(tmp_path, original, ['--rate', 4])
    assert set(second.topics) == set(first.topics)
    for topic in first.topics:
        assert per_topic(second, topic) == per_topic(first, topic), topic
        # Same log times too: the stamps drive log_time in lockstep mode.
        assert [m.log_time for m in second.messages([topic])] == \
            [m.log_time for m in first.messages([topic])]
    assert second.topics['/rlv/state/attitude'].qos_profiles[0]['durability'] == 1


def test_namespace_remap_filters_and_own_clock(tmp_path, ros_domain_id, original):
    first = bag_reader.BagReader(original)
    second = replay_and_record(
        tmp_path, original,
        ['--as-fast-as-possible', '--clock', '--topics', '/clock', '/rlv/state/attitude',
         '/rlv/state/odometry', '/rlv/control/torque_command', '--exclude',
         '/rlv/state/odometry', '--remap', '/rlv/control/torque_command:=/rlv/torque',
         '--namespace', '/seso', '/steso'],
        ['--topics', '/clock', '/seso/rlv/state/attitude', '/steso/rlv/state/attitude',
         '/seso/rlv/torque', '/steso/rlv/torque', '/seso/rlv/state/odometry'])
    assert set(second.topics) == {'/clock', '/seso/rlv/state/attitude',
                                  '/steso/rlv/state/attitude', '/seso/rlv/torque',
                                  '/steso/rlv/torque'}
    for ns in ('/seso', '/steso'):
        assert per_topic(second, ns + '/rlv/state/attitude') == \
            per_topic(first, '/rlv/state/attitude')
        assert per_topic(second, ns + '/rlv/torque') == \
            per_topic(first, '/rlv/control/torque_command')
    # --clock: one /clock per replayed log time, carrying that time. The player's /clock is
    # best effort (as the graph's): replayed as fast as possible, a burst may lose some on
    # the way to the recorder, so what arrived is each time at most once, in order, and
    # nearly all of them.
    clock_times = [m.log_time for m in second.messages(['/clock'])]
    expected = [m.log_time for m in first.messages(['/clock'])]
    assert clock_times == sorted(set(clock_times)) and set(clock_times) <= set(expected)
    assert len(clock_times) >= 0.9 * len(expected), (len(clock_times), len(expected))


def test_rate_scales_the_recorded_timing(tmp_path, ros_domain_id, original):
    """The replay never publishes a message before its due time ``(t - t0) / rate``.

    publish_time of the copy is the replay's own send time (DDS source timestamp). A replay
    that ignored --rate 0.5 would send the 1 s of recorded time in 1 s, not in 2 s; a loaded
    machine can only make it later. The 5 % allow for the instant between the schedule's
    start and the first send.
    """
    second = replay_and_record(tmp_path, original, ['--rate', 0.5, '--topics', '/clock',
                                                    '--start-offset', 2.0],
                               ['--log-time', 'wall'])
    sent = [m.publish_time for m in second.messages(['/clock'])]
    assert len(sent) == STEPS - 200  # --start-offset 2 s skips the first 200 steps
    recorded = [m.log_time for m in bag_reader.BagReader(original).messages(['/clock'])][200:]
    assert sent[-1] - sent[0] >= 0.95 * (recorded[-1] - recorded[0]) / 0.5


def test_bad_input_ends_with_a_clear_message(tmp_path, ros_domain_id, original):
    (tmp_path / 'junk.mcap').write_bytes(b'not an mcap file at all')
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (original / 'bag_0.mcap').read_bytes()
    (cut / 'cut_0.mcap').write_bytes(data[:len(data) // 2])
    flipped = tmp_path / 'flipped'
    flipped.mkdir()
    damaged = bytearray(data)
    for offset in range(len(data) // 3, len(data) // 3 + 50):
        damaged[offset] ^= 0xFF
    (flipped / 'flipped_0.mcap').write_bytes(bytes(damaged))
    with ProcessGroup() as group:
        junk = group.start('junk', python_module('rlv_recorder.replay_node',
                                                 tmp_path / 'junk.mcap'))
        bits = group.start('bits', python_module('rlv_recorder.replay_node', flipped,
                                                 '--as-fast-as-possible'))
        skipping = group.start('skipping', python_module(
            'rlv_recorder.replay_node', flipped, '--as-fast-as-possible', '--skip-damaged'))
        missing = group.start('missing', python_module(
            'rlv_recorder.replay_node', original, '--topics', '/rlv/state/attitude',
            '/rlv/nope'))
        nothing = group.start('nothing', python_module('rlv_recorder.replay_node',
                                                       tmp_path / 'absent'))
        truncated = group.start('truncated', python_module(
            'rlv_recorder.replay_node', cut, '--as-fast-as-possible'))
        recovered = group.start('recovered', python_module(
            'rlv_recorder.replay_node', cut, '--as-fast-as-possible', '--skip-damaged'))
        expect_unknown = group.start('expect_unknown', python_module(
            'rlv_recorder.replay_node', original, '--expect-subscribers', '/rlv/nope=1'))
        expect_bad = group.start('expect_bad', python_module(
            'rlv_recorder.replay_node', original, '--expect-subscribers', '/rlv/state/attitude'))
        for proc in (junk, missing, nothing, bits, truncated, expect_unknown, expect_bad):
            assert group.wait(proc, EVENT_TIMEOUT_S) == 2, group.logs()
        for proc in (skipping, recovered):
            assert group.wait(proc, EVENT_TIMEOUT_S) == 0, group.logs()
        assert 'not an MCAP file' in group.log(junk)
        assert 'no topic /rlv/nope' in group.log(missing)
        assert 'no bag at' in group.log(nothing)
        assert '/rlv/nope is not replayed' in group.log(expect_unknown)
        assert 'expected TOPIC=N' in group.log(expect_bad)
        for proc, name in ((bits, 'flipped_0.mcap'), (truncated, 'cut_0.mcap')):
            lines = group.log(proc).strip().splitlines()
            assert len(lines) == 1 and f'{name} is damaged: chunk ' in lines[0], lines
            assert '--skip-damaged' in lines[0] and 'Traceback' not in group.log(proc)
        assert 'truncated' in group.log(truncated)
        assert 'intact chunks' in group.log(skipping)
        assert 'intact chunks' in group.log(recovered)
    shutil.rmtree(cut)


def test_replay_waits_for_the_expected_subscribers_of_each_topic(tmp_path, ros_domain_id,
                                                                 original):
    """One recorder listens; two subscribers are expected on one topic: the replay names it
    and never publishes (a consumer joining after step 0 would miss it)."""
    with ProcessGroup() as group:
        start_recorder(group, tmp_path / 'copy')
        replay = group.start('replay', python_module(
            'rlv_recorder.replay_node', original, '--as-fast-as-possible',
            '--wait-for-subscribers', 1, '--expect-subscribers', '/rlv/state/attitude=2',
            '--wait-timeout', 5))
        assert group.wait(replay, EVENT_TIMEOUT_S) == 4, group.logs()
    log = group.log(replay)
    assert 'too few subscribers' in log and '/rlv/state/attitude (1 of 2)' in log, log
    assert 'replay: playing' not in log


@pytest.mark.parametrize('signum, code', [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupted_replay_exits_130_or_143_without_traceback(tmp_path, ros_domain_id,
                                                               original, signum, code):
    """Ctrl-C / SIGTERM while publishing (a recorder is subscribed, reliable QoS)."""
    with ProcessGroup() as group:
        recorder = start_recorder(group, tmp_path / 'copy')
        replay = group.start('replay', python_module(
            'rlv_recorder.replay_node', original, '--rate', 0.05, '--clock',
            '--wait-for-subscribers', 1))
        wait_until(lambda: 'replay: playing' in group.log(replay), 'replay start', group,
                   alive=[replay])
        replay.signal_group(signum)
        assert group.wait(replay, EVENT_TIMEOUT_S) == code, group.logs()
        group.interrupt(recorder)
        assert group.wait(recorder, EVENT_TIMEOUT_S) == 0, group.logs()
    log = group.log(replay)
    assert 'Traceback' not in log and 'Error' not in log, log
    assert f'interrupted ({signal.Signals(signum).name})' in log
    # What it said about --clock: the recorded /clock is replaced by its own.
    assert f'instead of the {STEPS} recorded /clock messages' in log


def test_topic_without_recorded_qos_is_replayed_with_an_offer_every_subscriber_accepts():
    """A bag with an empty offered_qos_profiles must still reach transient-local subscribers."""

    qos = qos_from_offers([])
    assert qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos.reliability == ReliabilityPolicy.RELIABLE
    # Discovery reports depth 0 for a remote publisher: the replay keeps the graph's history,
    # so that a sample dropped on the way can still be sent again.
    recorded = {'history': 3, 'depth': 0, 'reliability': 1, 'durability': 1}
    assert qos_from_offers([recorded]).depth == graph_qos.DATA_DEPTH
