"""Replay as a real process: record -> replay -> record is identical; renaming, filters,
/clock, timing by log time, and clear errors for bad, truncated or incomplete input."""
import json
import shutil
import statistics
import time

import pytest
from rlv_recorder.core import bag_reader
from ros_helpers import ProcessGroup, python_module
from test_recorder_processes import LOSSLESS_QOS, run_publisher, start_recorder

pytestmark = pytest.mark.integration

STEPS = 300


@pytest.fixture(scope='module')
def original(tmp_path_factory):
    """A recorded synthetic run (3 s of simulated time, every contract topic)."""
    import os
    tmp_path = tmp_path_factory.mktemp('original')
    domain = (os.getpid() * 7) % 90 + 1  # a domain of its own, away from the fixture's block
    env = dict(os.environ, ROS_DOMAIN_ID=str((domain + 50) % 100 + 1))
    with ProcessGroup(env=env) as group:
        recorder = start_recorder(group, tmp_path / 'bag')
        publisher, counts = run_publisher(group, tmp_path, STEPS, 300, extra=LOSSLESS_QOS)
        assert group.wait(publisher, 60) == 0, group.logs()
        time.sleep(0.3)
        group.interrupt(recorder)
        assert group.wait(recorder, 30) == 0, group.logs()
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
        assert group.wait(replay, 90) == 0, group.logs()
        time.sleep(0.5)
        group.interrupt(recorder)
        assert group.wait(recorder, 30) == 0, group.logs()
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
    # --clock: one /clock per replayed log time, carrying that time.
    clock_times = [m.log_time for m in second.messages(['/clock'])]
    assert clock_times == [m.log_time for m in first.messages(['/clock'])]


def test_rate_scales_the_recorded_timing(tmp_path, ros_domain_id, original):
    """Recorded with wall-clock log times, the replay's spacing is the recorded one / rate."""
    second = replay_and_record(tmp_path, original, ['--rate', 0.5, '--topics', '/clock',
                                                    '--start-offset', 2.0],
                               ['--log-time', 'wall'])
    times = [m.log_time for m in second.messages(['/clock'])]
    assert len(times) == STEPS - 200  # --start-offset 2 s skips the first 200 steps
    spacing = statistics.median(b - a for a, b in zip(times, times[1:]))
    assert 0.015 < spacing / 1e9 < 0.025  # 10 ms recorded / rate 0.5 = 20 ms


def test_bad_input_ends_with_a_clear_message(tmp_path, ros_domain_id, original):
    (tmp_path / 'junk.mcap').write_bytes(b'not an mcap file at all')
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (original / 'bag_0.mcap').read_bytes()
    (cut / 'cut_0.mcap').write_bytes(data[:len(data) // 2])
    with ProcessGroup() as group:
        junk = group.start('junk', python_module('rlv_recorder.replay_node',
                                                 tmp_path / 'junk.mcap'))
        missing = group.start('missing', python_module(
            'rlv_recorder.replay_node', original, '--topics', '/rlv/state/attitude',
            '/rlv/nope'))
        nothing = group.start('nothing', python_module('rlv_recorder.replay_node',
                                                       tmp_path / 'absent'))
        truncated = group.start('truncated', python_module(
            'rlv_recorder.replay_node', cut, '--as-fast-as-possible'))
        for proc in (junk, missing, nothing):
            assert group.wait(proc, 30) == 2, group.logs()
        assert group.wait(truncated, 60) == 0, group.logs()
        assert 'not an MCAP file' in group.log(junk)
        assert 'no topic /rlv/nope' in group.log(missing)
        assert 'no bag at' in group.log(nothing)
        assert 'truncated' in group.log(truncated)
    shutil.rmtree(cut)


def test_topic_without_recorded_qos_is_replayed_with_an_offer_every_subscriber_accepts():
    """A bag with an empty offered_qos_profiles must still reach transient-local subscribers."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    from rlv_recorder.replay_node import qos_from_offers

    qos = qos_from_offers([])
    assert qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos.reliability == ReliabilityPolicy.RELIABLE
