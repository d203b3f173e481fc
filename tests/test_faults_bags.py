"""Fault suite, bags: a recorder killed with SIGKILL leaves a bag readable to its last chunk,
one stopped with Ctrl-C a complete bag; a full disk stops the recorder with a clear error and
what was written stays readable; a truncated, corrupt or foreign file given to `analyze` or
`play` is one clear error line and exit status 1. Rows of docs/FAULTS.md."""
import errno
import os
import shutil
import signal
import struct
import subprocess
import time

import pytest
from harness import scaled

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(REPO, 'config')
FIG2 = [os.path.join(CONFIG, 'vsd.yaml'), os.path.join(CONFIG, 'fig2.yaml')]
# The system at 1 kHz of wall time: a steady stream that a recorder can keep up with.
SYSTEM_ARGS = ['--ros-args', '--params-file', FIG2[0], '--params-file', FIG2[1], '-p', 'mode:=realtime']
TOPICS = ['/joint_states', '/controller/state', '/effort_command', '/clock', '/setpoint']


def stream_messages(mcap_path, topic):
    """(log times, stamps) of `topic` read record by record (no summary needed), up to the
    first torn or corrupt record; and the reason the reading stopped ('' at a clean end)."""
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader
    channels, times, stamps, reason = {}, [], [], ''
    with open(mcap_path, 'rb') as f:
        try:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message) and channels.get(record.channel_id) == topic:
                    sec, nsec = struct.unpack_from('<iI', record.data, 4)
                    times.append(record.log_time)
                    stamps.append(sec * 1_000_000_000 + nsec)
        except Exception as exc:        # the torn tail: any reader error ends the readable part
            reason = f'{type(exc).__name__}: {exc}'
    return times, stamps, reason


def mcap_file(bag):
    files = sorted(bag.glob('*.mcap'))
    return files[0] if files else None


def wait_for_bytes(bag, size, proc, timeout=30.0):
    """Wait until the bag's .mcap holds `size` bytes (some chunks) while `proc` runs."""
    deadline = time.monotonic() + scaled(timeout)
    while time.monotonic() < deadline and proc.popen.poll() is None:
        f = mcap_file(bag)
        if f is not None and f.stat().st_size >= size:
            return True
        time.sleep(0.05)
    return False


def assert_increasing_stamps(stamps):
    assert stamps and all(b > a for a, b in zip(stamps, stamps[1:]))


def test_sigkilled_recorder_leaves_a_bag_readable_to_its_last_chunk(processes, run_exe, tmp_path):
    from vsd_bag.reader import BagError, BagReader
    system = processes('vsd_bringup', 'all_in_one', *SYSTEM_ARGS)
    bag = tmp_path / 'killed'
    rec = processes('vsd_bag', 'record', '-o', str(bag), '--chunk-interval', '0.2', '--no-parameters', *TOPICS)
    assert rec.wait_for('recording /controller/state', 30.0), rec.output
    assert wait_for_bytes(bag, 150_000, rec), rec.output      # several chunks on disk
    assert rec.kill(signal.SIGKILL) == -signal.SIGKILL
    assert not (bag / 'metadata.yaml').exists()
    with pytest.raises(BagError, match=r'truncated.*record --recover'):
        BagReader(bag)
    _, stamps, _ = stream_messages(mcap_file(bag), '/joint_states')
    assert len(stamps) > 50
    assert_increasing_stamps(stamps)
    r = run_exe('vsd_bag', 'record', '--recover', str(bag))
    assert r.returncode == 0 and 'messages on' in r.stdout, r.stdout + r.stderr
    with BagReader(bag) as reader:
        assert reader.topics['/joint_states'].count == len(stamps)   # every complete chunk
        assert reader.topics['/controller/state'].count > 100
    r = run_exe('vsd_bag', 'analyze', str(bag), '--no-figures', '-o', str(tmp_path / 'report'), timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert system.popen.poll() is None                      # the system never noticed


def test_ctrl_c_to_the_recorder_closes_a_complete_bag(processes, tmp_path):
    """SIGINT (what `make bench` and a user's Ctrl-C send) while 1 kHz topics flow: the
    interrupt waits for the write in progress, so the bag closes whole (CI once caught a
    torn chunk here, before record deferred the interrupt)."""
    import numpy as np
    from vsd_bag.reader import BagReader
    system = processes('vsd_bringup', 'all_in_one', *SYSTEM_ARGS)
    bag = tmp_path / 'stopped'
    rec = processes('vsd_bag', 'record', '-o', str(bag), '--chunk-interval', '0.2', '--no-parameters', *TOPICS)
    assert rec.wait_for('recording /controller/state', 30.0), rec.output
    assert wait_for_bytes(bag, 150_000, rec), rec.output      # several chunks on disk
    assert rec.kill(signal.SIGINT) == 0, rec.output
    assert 'Traceback' not in rec.output and 'closed' in rec.output, rec.output
    _, streamed, reason = stream_messages(mcap_file(bag), '/joint_states')
    assert reason == '' and len(streamed) > 100, reason
    with BagReader(bag) as reader:
        for topic in TOPICS:     # every topic through the message indices (the fast path)
            times, _ = reader.columns(topic, ['header.stamp.sec'] if topic != '/clock' else ['clock.sec'])
            assert len(times) == reader.topics[topic].count, topic
        _, cols = reader.columns('/joint_states', ['header.stamp.sec', 'header.stamp.nanosec'])
    stamps = cols['header.stamp.sec'].astype(np.int64) * 1_000_000_000 + cols['header.stamp.nanosec']
    assert list(stamps) == streamed                         # the summary matches the records
    assert_increasing_stamps(streamed)
    assert system.popen.poll() is None


SECOND_SUBSCRIBER = """
import sys, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node('second_subscriber')
node.create_subscription(JointState, 'joint_states', lambda m: None,
                         QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
end = time.monotonic() + float(sys.argv[1])
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05)
"""


def test_other_processes_coming_and_going_leave_no_hole(processes, tmp_path):
    """issue 16: a 197 ms hole in every 1 kHz topic of a bag, about when a send_goal started,
    nothing said. The node set as three lockstep processes (faster than real time), the
    recorder beside them; during the recording send_goal runs twice, a second subscriber
    comes and goes, and the recorder is stopped for 0.5 s (SIGSTOP: what a busy 2-core
    machine does to a process while another one starts, measured 0.34 s). Every state is in
    the bag, and the recorder reports no gap."""
    import json
    import sys
    import numpy as np
    from vsd_bag.reader import BagReader
    ros = ['--ros-args', '--params-file', FIG2[0]]
    start = ['-p', 'initial_state:=pose', '-p', 'initial_position:=[0.25, -0.31, 0.1]',
             '-p', 'initial_orientation_zxy_deg:=[90.0, -30.0, 0.0]']
    processes('vsd_sim', 'sim_node', *ros, *start)
    processes('vsd_controller', 'controller_node', *ros)
    processes('vsd_controller', 'goal_node', *ros)
    bag = tmp_path / 'busy'
    rec = processes('vsd_bag', 'record', '-o', str(bag), '--config', FIG2[0])
    for topic in ('/joint_states', '/effort_command', '/controller/state'):
        assert rec.wait_for(f'recording {topic} ', 60.0), rec.output
    send_goal = os.path.join(REPO, 'ros2_ws', 'install', 'vsd_controller', 'lib', 'vsd_controller', 'send_goal')
    env = os.environ.copy()
    for goal in (['0.35', '-0.31', '0.3', '--zxy', '90', '25', '0'], ['0.25', '-0.31', '0.1', '--zxy', '90', '-30', '0']):
        sub = subprocess.Popen([sys.executable, '-c', SECOND_SUBSCRIBER, '1.5'], env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        r = subprocess.run([send_goal, *goal, '--wait', '--timeout', f'{scaled(60):g}'], capture_output=True,
                           text=True, timeout=scaled(90), env=env)
        assert r.returncode == 0, r.stdout + r.stderr
        sub.wait(timeout=scaled(30))
        rec.popen.send_signal(signal.SIGSTOP)      # a recorder that gets no CPU for 0.5 s
        time.sleep(0.5)
        rec.popen.send_signal(signal.SIGCONT)
        time.sleep(0.5)
    assert rec.kill(signal.SIGINT) == 0, rec.output
    assert 'missing' not in rec.output.replace('MISSING', 'missing'), rec.output
    with BagReader(bag) as reader:
        gaps = json.loads(reader.metadata()['vsd_bag.stamp_gaps']['gaps'])
        stamps = {}
        for topic in ('/joint_states', '/effort_command', '/controller/state'):
            _, cols = reader.columns(topic, ['header.stamp.sec', 'header.stamp.nanosec'])
            stamps[topic] = cols['header.stamp.sec'].astype(np.int64) * 10**9 + cols['header.stamp.nanosec']
    assert gaps == {}
    for topic, t in stamps.items():
        steps = np.diff(t)
        assert len(t) > 3000 and steps.max() == 1_000_000, (topic, len(t), steps.max(), t[np.argmax(steps)])


@pytest.fixture
def small_disk(tmp_path):
    """A 512 KiB tmpfs (needs root: mount), unmounted after the test."""
    disk = tmp_path / 'disk'
    disk.mkdir()
    if os.geteuid() != 0 or shutil.which('mount') is None:
        pytest.skip('mounting a tmpfs needs root; test_full_disk_simulated covers the case')
    r = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=512k', 'tmpfs', str(disk)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f'cannot mount a tmpfs here ({r.stderr.strip()}); test_full_disk_simulated covers the case')
    yield disk
    subprocess.run(['umount', '-l', str(disk)], capture_output=True)


def test_full_disk_stops_the_recorder_and_keeps_what_was_written(processes, run_exe, small_disk, tmp_path):
    """A real full disk: the recorder exits 1 naming the file and the fix; the bag on the full
    disk reads up to the failure; a copy elsewhere is recovered and opens."""
    from vsd_bag.reader import BagReader
    processes('vsd_bringup', 'all_in_one', *SYSTEM_ARGS)
    bag = small_disk / 'run'
    rec = processes('vsd_bag', 'record', '-o', str(bag), '--chunk-interval', '0.2', '--no-parameters', *TOPICS)
    assert rec.wait_for('recording /controller/state', 30.0), rec.output
    code = rec.popen.wait(timeout=scaled(60))
    out = rec.output
    assert code == 1, out
    assert f'record: cannot write {bag}/run_0.mcap: disk full' in out, out
    assert f'record --recover {bag}' in out and 'Traceback' not in out, out
    assert 'Error occurred at' not in out and 'Exception in' not in out, out   # no callback stack
    _, stamps, reason = stream_messages(mcap_file(bag), '/joint_states')
    assert len(stamps) > 50 and reason                     # readable up to the torn end
    assert_increasing_stamps(stamps)
    copy = tmp_path / 'copy'
    shutil.copytree(bag, copy)
    r = run_exe('vsd_bag', 'record', '--recover', str(copy))
    assert r.returncode == 0, r.stdout + r.stderr
    with BagReader(copy) as reader:
        assert reader.topics['/joint_states'].count == len(stamps)


def test_full_disk_simulated(context, monkeypatch, tmp_path):
    """ENOSPC after 200 kB of bag, the recorder in the system's own process: the error names
    the file, the recorder stops, the control loop runs on, the bag is recovered."""
    from vsd_bag.reader import BagReader
    from vsd_bag.record import Recorder
    from vsd_bag.writer import BagWriteError, recover
    from vsd_bringup.system import System
    fds, real_write = [], os.write

    def opener(path, flags, mode):
        fds.append(os.open(path, flags, mode))
        return fds[-1]

    def write(fd, data):
        if fds and fd == fds[0] and os.fstat(fd).st_size + len(data) > 200_000:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_write(fd, data)

    system = System(param_files=FIG2, context=context)
    rec = Recorder(output=tmp_path / 'full', topics=TOPICS, context=context, opener=opener,
                   chunk_interval=0.05, snapshot_parameters=False, discovery_period=0.1)
    system.add_node(rec)
    monkeypatch.setattr(os, 'write', write)
    try:
        with pytest.raises(BagWriteError, match=r'full_0\.mcap: disk full.*record --recover'):
            system.run_until(60.0, timeout=scaled(60.0))
        t = system.sim_time
        system.run_until(t + 0.2, timeout=scaled(30.0))             # the loop is not held up by it
    finally:
        monkeypatch.undo()
        steps = system.sim.stats['steps']
        system.close()
    assert isinstance(rec.error, BagWriteError) and steps > 200
    assert recover(tmp_path / 'full').messages > 0
    with BagReader(tmp_path / 'full') as reader:
        assert reader.topics['/joint_states'].count > 100


# ---- parameters without a value, a replay beside live publishers (issue 26) -----------------
def test_a_parameter_without_a_value_is_recorded_as_unanswered_not_the_whole_node_lost(
        context, executor, spin, tmp_path, capfd):
    """rclpy answers a get_parameters batch with nothing when one name is an uninitialized
    parameter (issue 26: every bag's parameter records were empty): the recorder asks each name
    alone, records the others with their values, and says which gave none."""
    import json
    import rclpy
    from rclpy.parameter import Parameter
    from vsd_bag.reader import BagReader
    from vsd_bag.record import Recorder
    node = rclpy.create_node('stand_in', context=context)
    node.declare_parameter('kp', 512.0)
    node.declare_parameter('unset', Parameter.Type.DOUBLE_ARRAY)     # typed, no value
    node.declare_parameter('mode', 'lockstep')
    recorder = Recorder(output=tmp_path / 'params', topics=['/clock'], context=context,
                        discovery_period=0.1)
    executor.add_node(node)
    executor.add_node(recorder)
    try:
        assert spin(executor, lambda: '/stand_in' in recorder.parameters, 15.0)
    finally:
        recorder.destroy_node()
        node.destroy_node()
    with BagReader(tmp_path / 'params') as reader:
        meta = reader.metadata()
    record = {k: json.loads(v) for k, v in meta['parameters:/stand_in'].items()}
    assert record['kp'] == 512.0 and record['mode'] == 'lockstep' and record['unset'] is None
    assert meta['parameters_unanswered:/stand_in'] == {'unset': 'no value from get_parameters'}
    assert 'parameters of /stand_in: no value for unset' in capfd.readouterr().err


def test_play_warns_about_topics_with_live_publishers(context, executor, spin, tmp_path, capfd):
    """A replay beside running nodes (issue 26: replayed goals and commands drove a live
    system, play said nothing): every replayed topic another node publishes is named, with its
    publishers, once; a topic no one else publishes is not."""
    import rclpy
    from sensor_msgs.msg import JointState
    from vsd_bag.play import Player
    from vsd_bag.writer import BagWriter, qos_profile
    from vsd_ros.msgdefs import Definitions
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    with BagWriter(tmp_path / 'small', definitions=Definitions()) as bag:
        js = bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState', [qos_profile()])
        ck = bag.add_topic('/clock', 'rosgraph_msgs/msg/Clock', [qos_profile()])
        for k in range(1, 2001):
            msg = JointState(name=['joint1'], position=[0.0])
            msg.header.stamp.nanosec = k * 1_000_000 % 10**9
            msg.header.stamp.sec = k // 1000
            bag.write(js, k * 1_000_000, serialize_message(msg))
            bag.write(ck, k * 1_000_000, serialize_message(Clock(clock=msg.header.stamp)))
    node = rclpy.create_node('sim', context=context)       # a live sim's joint_states
    node.create_publisher(JointState, 'joint_states', 10)
    player = Player(tmp_path / 'small', context=context, topics=['/joint_states', '/clock'])
    executor.add_node(node)
    executor.add_node(player)
    try:
        assert spin(executor, lambda: '/joint_states' in player.live, 10.0), player.live
        assert player.live == {'/joint_states': ['/sim']}
        spin(executor, lambda: False, 0.6)                  # a later look warns not twice
    finally:
        player.destroy_node()
        node.destroy_node()
    err = capfd.readouterr().err
    assert err.count('/joint_states already has live publishers (/sim)') == 1, err
    assert 'ROS_DOMAIN_ID' in err and '/clock already' not in err


# ---- bad files -----------------------------------------------------------------------------
@pytest.fixture(scope='module')
def bad_files(tmp_path_factory):
    """A good bag and damaged or foreign variants of it: kind -> path. The good bag has a
    /controller/state, so that `analyze` reads its chunks (and `analyze good` succeeds)."""
    import numpy as np
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from vsd_bag import synthetic
    from vsd_ros.msgdefs import Definitions
    from vsd_bag.writer import BagWriter, qos_profile
    d = tmp_path_factory.mktemp('bags')
    good = d / 'good'
    definitions = Definitions()
    _, state = synthetic.templates(definitions)
    ns = np.arange(2000) * 1_000_000
    states = state.rows(len(ns), **{'header.stamp.sec': ns // 10**9,
                                    'header.stamp.nanosec': ns % 10**9,
                                    'pose.position.x': ns * 1e-9, 'energy': 1.0 / (1.0 + ns * 1e-9)})
    with BagWriter(good, chunk_size=4096, definitions=definitions) as bag:
        ch = bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState', [qos_profile()])
        cs = bag.add_topic('/controller/state', 'vsd_msgs/msg/ControllerState', [qos_profile()])
        for k in range(2000):
            m = JointState(name=[f'joint{i}' for i in range(1, 8)], position=[k * 1e-3] * 7,
                           velocity=[0.0] * 7, effort=[0.0] * 7)
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 1_000_000, 10**9)
            bag.write(ch, k * 1_000_000, serialize_message(m))
            bag.write(cs, k * 1_000_000, states[k].tobytes())
    mcap = mcap_file(good)
    size = mcap.stat().st_size
    paths = {}

    def variant(name, transform):
        target = d / name
        shutil.copytree(good, target)
        f = mcap_file(target)
        transform(f)
        paths[name] = target

    variant('truncated', lambda f: os.truncate(f, int(size * 0.6)))
    variant('no-footer', lambda f: os.truncate(f, size - 10))

    def corrupt(f):
        """64 zero bytes amid the compressed messages of the chunk in the middle of the file
        (not in a message index, which only analyze reads, nor between records)."""
        from mcap.reader import make_reader
        with open(f, 'rb') as stream:
            chunks = make_reader(stream).get_summary().chunk_indexes
        data = bytearray(f.read_bytes())
        mid = len(data) // 2
        c = min(chunks, key=lambda c: abs(c.chunk_start_offset + c.chunk_length // 2 - mid))
        assert c.compression == 'zstd' and c.compressed_size > 128
        at = c.chunk_start_offset + c.chunk_length - c.compressed_size // 2 - 32
        data[at:at + 64] = bytes(64)   # the records end the chunk record
        f.write_bytes(bytes(data))
    variant('corrupt-middle', corrupt)
    (d / 'picture.mcap').write_bytes(b'\x89PNG\r\n\x1a\n' + bytes(200))
    paths['foreign-binary'] = d / 'picture.mcap'
    paths['yaml-config'] = os.path.join(CONFIG, 'vsd.yaml')
    (d / 'empty.mcap').write_bytes(b'')
    paths['empty-file'] = d / 'empty.mcap'
    (d / 'empty-dir').mkdir()
    paths['empty-dir'] = d / 'empty-dir'
    (d / 'bad-meta').mkdir()
    (d / 'bad-meta' / 'metadata.yaml').write_text('rosbag2_bagfile_information: [\n')
    paths['garbage-metadata'] = d / 'bad-meta'
    paths['missing'] = d / 'no-such-bag'
    return paths


BAD_FILES = {
    'truncated': 'truncated',
    'no-footer': 'truncated',
    'corrupt-middle': 'corrupt chunk',
    'foreign-binary': 'not an MCAP file',
    'yaml-config': 'not an MCAP file',
    'empty-file': 'not an MCAP file',
    'empty-dir': 'not a bag',
    'garbage-metadata': 'not a bag',
    'missing': 'no such file or directory',
}


@pytest.mark.parametrize('tool', ['analyze', 'play'])
@pytest.mark.parametrize('kind', list(BAD_FILES))
def test_bad_file_is_one_clear_error(bad_files, run_exe, tool, kind):
    path = str(bad_files[kind])
    args = [path, '--no-figures', '-o', path + '_report'] if tool == 'analyze' else [path]
    r = run_exe('vsd_bag', tool, *args, timeout=60)
    err = r.stderr.strip()
    assert r.returncode == 1, (r.returncode, r.stdout, err)
    assert 'Traceback' not in r.stdout + err, err
    lines = [ln for ln in err.splitlines() if not ln.startswith('[')]   # ROS log lines aside
    assert len(lines) == 1 and lines[0].startswith(f'{tool}: '), err
    assert os.path.basename(path) in lines[0] and BAD_FILES[kind] in lines[0], err
