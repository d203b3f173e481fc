"""A bag recorded beside the running nodes (issue 26): it holds every node's parameters with
their values, and its time span is its data's.

The recorder joins a system that has already run 0.3 s of sim time and is paused (no /clock
then), so its own start-up /rosout lines come before any /clock, as they do when `record`
starts beside a running sim.
"""
import json
from pathlib import Path

import pytest
import rclpy
from rclpy.parameter import Parameter

REPO = Path(__file__).resolve().parents[1]
FIG2 = [REPO / 'config' / 'vsd.yaml', REPO / 'config' / 'fig2.yaml']
NODES = ('sim', 'controller', 'goal')


@pytest.fixture(scope='module')
def live_bag(tmp_path_factory):
    """(bag path, {node: {name: value}} as the nodes held them, sim time the recorder joined)."""
    from vsd_bag.record import Recorder
    from vsd_bringup.system import System
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    bag = tmp_path_factory.mktemp('live') / 'run'
    system = None
    try:
        system = System(param_files=FIG2, context=ctx,
                        overrides={'controller': [Parameter('kp', value=512.0)]})
        system.run_until(0.3, timeout=120.0)
        system.sim.set_paused(True)
        joined = system.sim.physics.time
        recorder = Recorder(output=bag, context=ctx, discovery_period=0.1)
        system.add_node(recorder)
        assert system.spin_until(lambda: all(f'/{n}' in recorder.parameters for n in NODES), 30.0), \
            sorted(recorder.parameters)
        system.spin_until(lambda: False, 0.3)       # its own start-up lines reach /rosout
        system.sim.set_paused(False)
        system.run_until(joined + 0.3, timeout=120.0)
        system.sim.set_paused(True)
        held = {name: {p: _plain(node.get_parameter(p).value) for p in node._parameters}
                for name, node in zip(NODES, (system.sim, system.controller, system.goal))}
        recorder.destroy_node()
    finally:
        if system is not None:
            system.close()
        rclpy.try_shutdown(context=ctx)
    return bag, held, joined


def _plain(v):
    return list(v) if hasattr(v, '__len__') and not isinstance(v, str) else v


def test_the_bag_holds_every_nodes_parameters_with_their_values(live_bag):
    """Every parameter each node lists, with the value it holds (kp 512 as given), the empty
    lists (joint_armature, world_to_base, ...) included: rclpy answered the whole batch with
    nothing while one of them was an uninitialized double[] (every record was empty)."""
    from vsd_bag.reader import BagReader
    bag, held, _ = live_bag
    with BagReader(bag) as r:
        meta = r.metadata()
    for node in NODES:
        record = {k: json.loads(v) for k, v in meta[f'parameters:/{node}'].items()}
        assert record == held[node], node
        assert f'parameters_unanswered:/{node}' not in meta
    assert meta['parameters:/controller']['kp'] == '512.0'
    assert meta['parameters:/sim']['joint_armature'] == '[]'


def test_the_bag_starts_at_its_data_not_at_log_time_zero(live_bag):
    """metadata.yaml's start and duration are the data's: the recorder's own /rosout lines
    from before the first /clock are logged at that first /clock (they were logged at 0, so a
    bag of 0.3-0.6 s said it started at 0)."""
    from vsd_bag.reader import BagReader
    bag, _, joined = live_bag
    with BagReader(bag) as r:
        times = [t for _, t, _ in r.messages()]
        rosout = [t for _, t, _ in r.messages(['/rosout'])]
        info = r.bag_metadata()
    joined_ns = round(joined * 1e9)
    assert min(times) >= joined_ns - 20_000_000, (min(times), joined_ns)   # the /tf_static, /clock of the join
    assert rosout and min(rosout) >= joined_ns - 20_000_000
    start = info['starting_time']['nanoseconds_since_epoch']
    assert start == min(times) and info['duration']['nanoseconds'] == max(times) - min(times)
    assert 0.25e9 < info['duration']['nanoseconds'] < 0.4e9
