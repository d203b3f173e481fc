"""The workspace itself: packages in the ament index, executables where `ros2 run` looks,
and every vsd_msgs interface carried over a real DDS topic or service with its fields intact."""
import ast
import os

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INSTALL = os.path.join(REPO, 'ros2_ws', 'install')
PACKAGES = ['vsd_msgs', 'vsd_core', 'vsd_controller', 'vsd_sim', 'vsd_bag', 'vsd_bringup', 'vsd_study', 'vsd_viz', 'vsd_ros']


def console_scripts(pkg):
    """The console_scripts a package's setup.py declares, read from its source."""
    tree = ast.parse(open(os.path.join(REPO, 'src', pkg, 'setup.py')).read())
    scripts = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    scripts += [elt.value.split('=')[0].strip() for elt in value.elts]
    return scripts


def test_every_source_package_is_built():
    src = sorted(d for d in os.listdir(os.path.join(REPO, 'src'))
                 if os.path.exists(os.path.join(REPO, 'src', d, 'package.xml')))
    assert src == sorted(PACKAGES)


@pytest.mark.parametrize('pkg', PACKAGES)
def test_package_in_ament_index_of_the_workspace(pkg):
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    assert get_package_prefix(pkg) == os.path.join(INSTALL, pkg)
    assert os.path.exists(os.path.join(get_package_share_directory(pkg), 'package.xml'))


@pytest.mark.parametrize('pkg', ['vsd_core', 'vsd_controller', 'vsd_sim', 'vsd_bag', 'vsd_bringup', 'vsd_study',
                                 'vsd_viz'])
def test_executables_where_ros2_run_finds_them(pkg):
    """`ros2 run PKG EXE` executes PREFIX/lib/PKG/EXE; each declared script must be there."""
    declared = console_scripts(pkg)
    assert declared, f'{pkg} declares no executables'
    for exe in declared:
        path = os.path.join(INSTALL, pkg, 'lib', pkg, exe)
        assert os.access(path, os.X_OK), f'{path} missing or not executable'
        shebang = open(path).readline()
        interpreter = shebang[2:].split()[0]
        assert os.access(interpreter, os.X_OK), f'{path}: interpreter {interpreter} missing'


def test_config_installed_with_vsd_core():
    from ament_index_python.packages import get_package_share_directory
    share = os.path.join(get_package_share_directory('vsd_core'), 'config')
    for name in os.listdir(os.path.join(REPO, 'config')):
        if name.endswith('.yaml'):
            assert os.path.exists(os.path.join(share, name)), f'{name} not installed'


def _round_trip(context, executor, spin, msg_type, msg, qos=10):
    node = __import__('rclpy').create_node('round_trip', context=context)
    received = []
    node.create_subscription(msg_type, 'round_trip', received.append, qos)
    pub = node.create_publisher(msg_type, 'round_trip', qos)
    executor.add_node(node)
    # Publish until discovery completes and the first sample arrives.
    assert spin(executor, lambda: received or pub.publish(msg), timeout=10.0, step=0.05)
    node.destroy_node()
    return received[0]


def _controller_state():
    from vsd_msgs.msg import ControllerState
    m = ControllerState()
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = 12, 345, 'base_link'
    m.orientation_error = ControllerState.ORIENTATION_ERROR_EULER_ZYX
    m.setpoint_active = True
    m.pose.position.x, m.pose.orientation.w = 0.35, 0.5
    m.setpoint.position.z = 0.3
    m.velocity.angular.y = -0.25
    m.e_p.x, m.eta_tilde, m.eps_tilde.z, m.e_o.y = 1e-3, -0.7, 0.1, 0.2
    m.orientation_error_angle = 3.0
    m.euler_zxy.x, m.euler_zyx.y, m.e_phi.z, m.jacobian_condition = 1.57, 1.5, -3.1, 1e6
    m.energy, m.kinetic_energy, m.position_potential = 9.5, 1.5, 3.0
    m.orientation_potential, m.orientation_potential_paper, m.dissipation = 5.0, 1.25, 0.75
    m.tau = [float(i) for i in range(7)]
    m.tau_position = [-1.0] * 7
    m.tau_orientation = [2.0] * 7
    m.tau_damping = [0.5] * 7
    m.tau_gravity = [9.81] * 7
    m.tau_posture = [0.0] * 7
    m.saturated = True
    return m


def _effort_command():
    from vsd_msgs.msg import EffortCommand
    m = EffortCommand()
    m.header.stamp.sec, m.header.stamp.nanosec = 3, 1_000_000
    m.name = [f'joint{i}' for i in range(1, 8)]
    m.effort = [0.1 * i for i in range(7)]
    return m


def _goal_status():
    from vsd_msgs.msg import GoalStatus
    m = GoalStatus()
    m.status, m.goal_id = GoalStatus.STATUS_REACHED, 4
    m.setpoint.header.frame_id = 'base_link'
    m.setpoint.pose.position.y = -0.31
    m.position_error, m.orientation_error = 2e-4, 1e-3
    m.position_tolerance, m.orientation_tolerance, m.time_within_tolerance = 1e-3, 2e-3, 0.5
    m.reason = 'quaternion normalised'
    return m


def _sim_status():
    from vsd_msgs.msg import SimStatus
    m = SimStatus()
    m.mode, m.paused, m.steps, m.sim_time = SimStatus.MODE_REALTIME, True, 2**40, 12.5
    m.real_time_factor, m.period_jitter_p50 = 0.999, 1e-5
    m.period_jitter_p99, m.period_jitter_max = 1.5e-4, 2e-3
    m.missed_cycles, m.command_timeouts = 3, 4
    m.rejected_commands, m.clamped_commands = 5, 6
    m.real_time_factor_target, m.max_command_age = 1.0, 5e-3
    m.command_age_p50, m.command_age_p99, m.command_age_max = 1e-3, 2e-3, 4e-3
    m.late_commands, m.expired_commands, m.expired_steps, m.skipped_states = 7, 8, 9, 2**33
    return m


def _controller_status():
    from vsd_msgs.msg import ControllerStatus
    m = ControllerStatus()
    m.header.stamp.sec, m.header.stamp.nanosec = 4, 5_000_000
    m.states_answered, m.skipped_states, m.too_old_states, m.rejected_states = 2**40, 11, 12, 13
    m.compute_time_p50, m.compute_time_p99, m.compute_time_max = 1e-4, 3e-4, 2e-3
    m.state_age_p50, m.state_age_p99, m.state_age_max = 0.0, 1e-3, 1e-2
    m.max_state_age, m.answer_rate, m.stale = 5e-3, 998.5, True
    return m


@pytest.mark.parametrize('make', [_controller_state, _effort_command, _goal_status, _sim_status,
                                  _controller_status])
def test_message_round_trip(context, executor, spin, make):
    sent = make()
    got = _round_trip(context, executor, spin, type(sent), sent)
    assert got == sent
    assert got != type(sent)()      # real values crossed the wire: `==` above is not vacuous


def test_services_round_trip(context, executor, spin):
    import rclpy
    from vsd_msgs.srv import ResetSim, StepSim
    node = rclpy.create_node('services', context=context)
    seen = {}

    def on_step(req, resp):
        seen['step'] = req.steps
        resp.success, resp.message, resp.sim_time = True, 'stepped', 0.001 * req.steps
        return resp

    def on_reset(req, resp):
        seen['reset'] = (req.target, list(req.joint_positions), req.pose.position.x)
        resp.success, resp.joint_positions = True, list(req.joint_positions)
        return resp

    node.create_service(StepSim, 'step', on_step)
    node.create_service(ResetSim, 'reset', on_reset)
    step = node.create_client(StepSim, 'step')
    reset = node.create_client(ResetSim, 'reset')
    executor.add_node(node)
    assert spin(executor, lambda: step.service_is_ready() and reset.service_is_ready(), 10.0)
    f1 = step.call_async(StepSim.Request(steps=250))
    req = ResetSim.Request(target=ResetSim.Request.TARGET_JOINTS, joint_positions=[0.1] * 7)
    req.pose.position.x = 0.4
    f2 = reset.call_async(req)
    assert spin(executor, lambda: f1.done() and f2.done(), 10.0)
    assert seen == {'step': 250, 'reset': (1, [0.1] * 7, 0.4)}
    assert f1.result().success and f1.result().sim_time == pytest.approx(0.25)
    assert list(f2.result().joint_positions) == [0.1] * 7
    node.destroy_node()


def test_activate_alone_gives_the_workspace(tmp_path):
    """`. .venv/bin/activate` in a fresh shell is all a user needs (issue 26: vsd_msgs did not
    import, the workspace was not sourced): vsd_msgs and the vsd packages import from
    ros2_ws/install, and the ament index has them, as `source install/setup.bash` gives."""
    import subprocess
    env = {'PATH': '/usr/bin:/bin', 'HOME': str(tmp_path)}
    script = (f'. {REPO}/.venv/bin/activate && python -c "'
              'import vsd_msgs.msg, vsd_bag, ament_index_python.packages as a; '
              'print(vsd_msgs.msg.SimStatus.__module__, vsd_bag.__file__, '
              "a.get_package_prefix('vsd_msgs'))\"")
    out = subprocess.run(['bash', '-c', script], capture_output=True, text=True, timeout=60, env=env)
    assert out.returncode == 0, out.stderr
    module, bag_file, prefix = out.stdout.split()
    assert module.startswith('vsd_msgs.msg')
    assert bag_file.startswith(os.path.join(INSTALL, 'vsd_bag')) and prefix == os.path.join(INSTALL, 'vsd_msgs')
