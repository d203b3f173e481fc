"""Fault suite, command lines: bad arguments to every installed executable give the usage and
a one-line reason on stderr and exit status 2 (argparse's), never a traceback; `-h` gives the
usage and exit 0. Rows of docs/FAULTS.md."""
import pytest

BAD_ROS = ['--ros-args', '-p']          # a trailing -p: rcl cannot parse it
CASES = {
    # id: (package, executable, arguments, text stderr must contain)
    'sim_node-unknown-option': ('vsd_sim', 'sim_node', ['--bogus'], 'unrecognized arguments: --bogus'),
    'sim_node-stray-argument': ('vsd_sim', 'sim_node', ['config/vsd.yaml'], 'unrecognized arguments: config/vsd.yaml'),
    'sim_node-bad-ros-args': ('vsd_sim', 'sim_node', BAD_ROS, "invalid ROS arguments: Failed to parse ROS arguments: Couldn't parse trailing -p flag"),
    'sim_node-bad-remap': ('vsd_sim', 'sim_node', ['--ros-args', '-r', 'joint_states'], 'invalid ROS arguments'),
    'controller_node-unknown-option': ('vsd_controller', 'controller_node', ['--kp', '400'], 'unrecognized arguments: --kp 400'),
    'controller_node-bad-ros-args': ('vsd_controller', 'controller_node', ['--ros-args', '-p', 'kp'], 'invalid ROS arguments'),
    'goal_node-stray-argument': ('vsd_controller', 'goal_node', ['goal.yaml'], 'unrecognized arguments: goal.yaml'),
    'goal_node-params-file-missing-value': ('vsd_controller', 'goal_node', ['--ros-args', '--params-file'], 'invalid ROS arguments'),
    'all_in_one-bad-executor': ('vsd_bringup', 'all_in_one', ['--executor', 'multi'], "invalid choice: 'multi'"),
    'all_in_one-unknown-option': ('vsd_bringup', 'all_in_one', ['--bogus'], 'unrecognized arguments: --bogus'),
    'all_in_one-bad-ros-args': ('vsd_bringup', 'all_in_one', BAD_ROS, 'invalid ROS arguments'),
    'send_goal-no-arguments': ('vsd_controller', 'send_goal', [], 'the following arguments are required: x, y, z'),
    'send_goal-two-angles': ('vsd_controller', 'send_goal', ['0.3', '-0.3', '0.3', '--zxy', '90', '0'], 'expected 3 arguments'),
    'send_goal-not-a-number': ('vsd_controller', 'send_goal', ['0.3', 'left', '0.3', '--zxy', '90', '0', '0'], "invalid float value: 'left'"),
    'send_goal-infinite': ('vsd_controller', 'send_goal', ['0.3', 'inf', '0.3', '--quat', '0', '0', '0', '1'], 'must be finite numbers'),
    'send_goal-zero-timeout': ('vsd_controller', 'send_goal', ['0.3', '-0.3', '0.3', '--zxy', '90', '0', '0', '--timeout', '0'], '--timeout must be > 0'),
    'send_goal-bad-ros-args': ('vsd_controller', 'send_goal', ['0.3', '-0.3', '0.3', '--zxy', '90', '0', '0', *BAD_ROS], 'invalid ROS arguments'),
    'record-chunk-interval': ('vsd_bag', 'record', ['--chunk-interval', '0'], '--chunk-interval must be in (0, 1] s'),
    'record-log-time': ('vsd_bag', 'record', ['--log-time', 'lunar'], "invalid choice: 'lunar'"),
    'record-missing-config': ('vsd_bag', 'record', ['--config', '/no/such/file.yaml'], '--config: no such file: /no/such/file.yaml'),
    'record-recover-without-bag': ('vsd_bag', 'record', ['--recover'], 'expected one argument'),
    'record-bad-ros-args': ('vsd_bag', 'record', BAD_ROS, 'invalid ROS arguments'),
    'play-no-bag': ('vsd_bag', 'play', [], 'the following arguments are required: bag'),
    'play-zero-rate': ('vsd_bag', 'play', ['some_bag', '--rate', '0'], '--rate must be > 0'),
    'play-negative-clock': ('vsd_bag', 'play', ['some_bag', '--clock', '-5'], '--clock HZ must be > 0'),
    'play-bad-ros-args': ('vsd_bag', 'play', ['some_bag', *BAD_ROS], 'invalid ROS arguments'),
    'analyze-no-bag': ('vsd_bag', 'analyze', [], 'the following arguments are required: BAG'),
    'analyze-three-bags': ('vsd_bag', 'analyze', ['a', 'b', 'c'], 'give one bag, or two to compare'),
    'analyze-bad-band': ('vsd_bag', 'analyze', ['a', '--band', '2'], '--band must be in (0, 1)'),
    'demo-unknown-run': ('vsd_bringup', 'demo', ['--only', 'no-such-run'], "unknown run(s) ['no-such-run']"),
    'demo-zero-duration': ('vsd_bringup', 'demo', ['--duration', '0'], '--duration must be > 0'),
    'echo-no-topic': ('vsd_ros', 'echo', [], 'the following arguments are required: topic'),
    'echo-zero-count': ('vsd_ros', 'echo', ['sim/status', '--count', '0'], '--count must be >= 1'),
    'param-unknown-verb': ('vsd_ros', 'param', ['set', '/controller'], "invalid choice: 'set'"),
    'param-get-without-name': ('vsd_ros', 'param', ['get', '/controller'], 'get needs the parameter name'),
}
# What is not there (issue 26): exit 1 with the reason, after the --timeout.
NOT_THERE = {
    'echo-no-publisher': ('echo', ['no/such_topic', '--timeout', '1'], 'echo: no publisher of /no/such_topic within 1 s'),
    'param-no-node': ('param', ['dump', '/no_such_node', '--timeout', '1'], 'param: node /no_such_node not found'),
}


@pytest.mark.parametrize('case', list(CASES))
def test_bad_arguments_give_usage_and_exit_2(case, run_exe):
    pkg, exe, args, text = CASES[case]
    r = run_exe(pkg, exe, *args)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert f'usage: {exe}' in r.stderr, r.stderr
    assert text in r.stderr, r.stderr
    assert 'Traceback' not in r.stdout + r.stderr


@pytest.mark.parametrize('pkg, exe', [('vsd_sim', 'sim_node'), ('vsd_controller', 'controller_node'),
                                      ('vsd_controller', 'goal_node')])
def test_help_of_a_node_gives_usage_and_exit_0(pkg, exe, run_exe):
    r = run_exe(pkg, exe, '-h')
    assert r.returncode == 0 and f'usage: {exe}' in r.stdout and '--ros-args' in r.stdout, r.stdout


@pytest.mark.parametrize('case', list(NOT_THERE))
def test_a_topic_or_node_that_is_not_there_is_exit_1_with_the_reason(case, run_exe):
    exe, args, text = NOT_THERE[case]
    r = run_exe('vsd_ros', exe, *args)
    assert r.returncode == 1 and text in r.stderr, (r.returncode, r.stdout, r.stderr)
    assert 'Traceback' not in r.stdout + r.stderr
