"""The record executable as a process: SIGTERM, and Ctrl-C while messages flow, close the bag;
SIGKILL loses at most ~1 s."""
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from harness import scaled

PUBLISH_S = 2.5  # s of wall time at 1 kHz


def _run(context, executor, tmp_path, sig):
    """Start `record`, publish joint_states + /clock at 1 kHz, send `sig`; returns what was sent."""
    import rclpy
    from builtin_interfaces.msg import Time
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    node = rclpy.create_node('stand_in_sim', context=context)
    js_pub = node.create_publisher(JointState, 'joint_states',
                                   QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    clock_pub = node.create_publisher(Clock, '/clock', 10)
    executor.add_node(node)
    bag = tmp_path / 'proc'
    log = open(tmp_path / 'record.log', 'w')
    proc = subprocess.Popen([sys.executable, '-m', 'vsd_bag.record', '-o', str(bag),
                             '--no-parameters', '/joint_states', '/clock'],
                            stdout=log, stderr=subprocess.STDOUT)
    sent = []
    try:
        deadline = time.monotonic() + scaled(30.0)
        while js_pub.get_subscription_count() < 1 or clock_pub.get_subscription_count() < 1:
            assert time.monotonic() < deadline, 'the recorder never subscribed'
            assert proc.poll() is None, (tmp_path / 'record.log').read_text()
            executor.spin_once(timeout_sec=0.05)
        names = [f'joint{i}' for i in range(1, 8)]
        t0 = time.monotonic()
        while time.monotonic() - t0 < PUBLISH_S:
            due = int((time.monotonic() - t0) * 1000.0)
            while len(sent) < due:
                k = len(sent) + 1
                stamp = Time(sec=k // 1000, nanosec=(k % 1000) * 1_000_000)
                js = JointState(name=names, position=[k * 1e-3] * 7, velocity=[0.0] * 7,
                                effort=[0.0] * 7)
                js.header.stamp = stamp
                clock_pub.publish(Clock(clock=stamp))
                data = serialize_message(js)
                js_pub.publish(data)
                sent.append((time.monotonic(), data))
            executor.spin_once(timeout_sec=0.0005)
        if sig == signal.SIGTERM:
            time.sleep(1.0)  # let the recorder take in the tail before it closes
        kill_time = time.monotonic()
        proc.send_signal(sig)
        code = proc.wait(timeout=scaled(15.0))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        log.close()
        node.destroy_node()
    return bag, sent, kill_time, code


def test_sigterm_closes_the_bag_cleanly(context, executor, tmp_path):
    from vsd_bag.reader import BagReader
    bag, sent, _, code = _run(context, executor, tmp_path, signal.SIGTERM)
    assert code == 0, (tmp_path / 'record.log').read_text()
    assert (bag / 'metadata.yaml').is_file()
    with BagReader(bag) as r:
        got = [bytes(d) for _, _, d in r.messages(['/joint_states'])]
        assert r.topics['/clock'].count == len(sent)
    assert got == [bytes(d) for _, d in sent]


def test_ctrl_c_while_messages_flow_closes_the_bag_cleanly(context, executor, tmp_path):
    """SIGINT lands among the writes (no pause before it): the bag still closes complete."""
    from vsd_bag.reader import BagReader
    bag, sent, kill_time, code = _run(context, executor, tmp_path, signal.SIGINT)
    log = (tmp_path / 'record.log').read_text()
    assert code == 0 and 'Traceback' not in log, log
    assert (bag / 'metadata.yaml').is_file()
    with BagReader(bag) as r:
        times, cols = r.columns('/joint_states', ['position'])   # the index-driven fast path
        got = [bytes(d) for _, _, d in r.messages(['/joint_states'])]
        assert r.topics['/joint_states'].count == len(got) == len(times)
    assert got == [bytes(d) for _, d in sent[:len(got)]]
    assert np.array_equal(cols['position'][:, 0], 1e-3 * np.arange(1, len(got) + 1))
    old = sum(1 for t, _ in sent if t < kill_time - 1.0)
    assert len(got) >= old > 1000, (len(got), old, len(sent))


def test_sigkill_leaves_a_bag_readable_to_its_last_chunk(context, executor, tmp_path):
    from vsd_bag.reader import BagError, BagReader
    from vsd_bag.record import main as record_main
    bag, sent, kill_time, code = _run(context, executor, tmp_path, signal.SIGKILL)
    assert code == -signal.SIGKILL
    assert not (bag / 'metadata.yaml').exists()
    with pytest.raises(BagError, match='truncated'):
        BagReader(bag)
    assert record_main(['--recover', str(bag)]) == 0
    with BagReader(bag) as r:
        got = [bytes(d) for _, _, d in r.messages(['/joint_states'])]
        assert r.topics['/joint_states'].count == len(got)
    # A prefix of what was sent, byte-equal, holding everything older than 1 s at the kill.
    assert got == [bytes(d) for _, d in sent[:len(got)]]
    old = sum(1 for t, _ in sent if t < kill_time - 1.0)
    assert len(got) >= old > 1000, (len(got), old, len(sent))
    assert (bag / 'metadata.yaml').is_file()


def test_record_bad_arguments_give_usage(capsys):
    from vsd_bag.record import main
    for args in (['--chunk-interval', '5'], ['--config', '/no/such/file.yaml'], ['--bogus']):
        with pytest.raises(SystemExit) as info:
            main(args)
        assert info.value.code == 2
        assert 'usage: record' in capsys.readouterr().err


def test_recover_of_a_non_bag_is_one_clear_error(tmp_path, capsys):
    from vsd_bag.record import main
    (tmp_path / 'x.mcap').write_bytes(b'not an mcap file')
    assert main(['--recover', str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert 'x.mcap' in err and 'not an MCAP file' in err


def test_play_bad_arguments_and_bad_bag(tmp_path, capsys):
    from vsd_bag.play import main
    for args in ([], ['bag', '--rate', '0'], ['bag', '--clock', '-1']):
        with pytest.raises(SystemExit) as info:
            main(args)
        assert info.value.code == 2
        assert 'usage: play' in capsys.readouterr().err
    assert main([str(tmp_path / 'missing')]) == 1
    err = capsys.readouterr().err
    assert err.startswith('play: ') and 'no such file' in err
