"""`vsd-run vsd_ros echo` and `vsd-run vsd_ros param` (issue 26: nothing let a user watch a
status topic or read a parameter without writing rclpy): the installed executables beside the
node set running in this process, as `ros2 topic echo` / `ros2 param` are used on a stock
install."""
import time
from pathlib import Path

import pytest
import yaml
from rclpy.parameter import Parameter
from vsd_msgs.msg import GoalStatus

from vsd_bringup.system import System

REPO = Path(__file__).resolve().parents[1]
FIG2 = [REPO / 'config' / 'vsd.yaml', REPO / 'config' / 'fig2.yaml']


@pytest.fixture(scope='module')
def system():
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    s = System(param_files=FIG2, context=ctx, overrides={'controller': [Parameter('kp', value=512.0)]})
    yield s
    s.close()
    rclpy.try_shutdown(context=ctx)


def _run(processes, system, exe, *args, timeout=60.0):
    """Run `vsd_ros EXE ARGS` while this process's nodes spin; (exit status, output)."""
    p = processes('vsd_ros', exe, *args)
    deadline = time.monotonic() + timeout
    while p.popen.poll() is None:
        assert time.monotonic() < deadline, f'{exe} {args} still running after {timeout} s:\n{p.output}'
        system.executor.spin_once(timeout_sec=0.01)
    out = p.output
    return p.stop(), out


@pytest.mark.parametrize('topic, field, value', [
    ('goal/status', 'status', GoalStatus.STATUS_REACHED), ('sim/status', 'mode', 'lockstep')])
def test_echo_once_prints_one_message_as_yaml(processes, system, topic, field, value):
    assert system.spin_until(lambda: system.goal._status.status == GoalStatus.STATUS_REACHED, 60.0)
    code, out = _run(processes, system, 'echo', topic, '--once')
    assert code == 0, out
    docs = [d for d in yaml.safe_load_all(out) if isinstance(d, dict)]
    assert len(docs) == 1, out
    assert docs[0][field] == value and 'header' in docs[0], out


def test_param_dump_get_and_list_read_the_running_node(processes, system, tmp_path):
    import rclpy
    from vsd_controller.controller_node import ControllerNode
    code, out = _run(processes, system, 'param', 'dump', '/controller')
    assert code == 0, out
    dumped = yaml.safe_load(out)['/controller']['ros__parameters']
    assert dumped['kp'] == 512.0 and dumped['use_sim_time'] is True
    assert dumped['joint_armature'] == [] and dumped['orientation_error'] == 'quaternion'
    assert set(dumped) >= {s.name for s in system.controller.param_specs}
    # The dump is a params file: a controller started from it has the running one's values.
    (tmp_path / 'controller.yaml').write_text(out)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        again = ControllerNode(context=ctx, cli_args=['--ros-args', '--params-file', str(tmp_path / 'controller.yaml')])
        assert again.p == system.controller.p
        again.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    code, out = _run(processes, system, 'param', 'get', '/controller', 'kp')
    assert (code, out.strip()) == (0, '512.0')
    code, out = _run(processes, system, 'param', 'list', 'goal')
    assert code == 0 and 'settle_time' in out.split(), out


def test_a_parameter_the_node_does_not_have_is_exit_1_with_the_reason(processes, system):
    code, out = _run(processes, system, 'param', 'get', '/controller', 'kpp')
    assert code == 1 and 'param: /controller has no parameter kpp' in out, out
