"""A study on a real Ray cluster of two nodes on this machine (tests/ray_cluster.py: two `ray
start` processes from the .venv without the colcon workspace, token authentication on, as a
user starts them): the trials spread over both nodes and give the serial numbers bit for bit;
a node killed mid-study loses no trial; a node that cannot import the trials' code is one
clear error before any trial runs. The study runs through the CLI with --address, as a user
runs it. The cluster is stopped by process group in every case (never `ray stop`)."""
import os
import subprocess
import sys
import time

import pytest
import yaml

import ray_cluster
from vsd_study import execute, spec, table

STUDY = {'name': 'cluster', 'arm': 'paper', 'scenarios': ['fig2'], 'duration': 1.0,
         'gains': {'c0': 0.05},
         'parameters': {'zeta_p': {'values': [0.03, 1.5]}, 'self_motion_deg': {'values': [-40.0, 0.0, 60.0]}},
         'sampler': {'kind': 'grid'}}


@pytest.fixture(scope='module')
def cluster():
    c = ray_cluster.Cluster(head_cpus=1)
    try:
        c.wait_nodes(1)
        yield c
    finally:
        c.stop()


def _file(tmp_path, doc):
    path = tmp_path / 'study.yaml'
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _run(cluster, path, out, timeout=300):
    """The CLI with --address in its own process: (exit status, stdout + stderr)."""
    r = subprocess.run([sys.executable, '-m', 'vsd_study.cli', 'run', str(path), '--address', cluster.address,
                        '-o', str(out), '--no-analysis', '--quiet'], env=cluster.env, capture_output=True,
                       text=True, timeout=timeout)
    return r.returncode, r.stdout + r.stderr


def _numbers(rows):
    return {r['key']: {k: v for k, v in r.items() if k not in ('wall_s', 'node')} for r in rows}


def _serial(path, tmp_path):
    study = spec.load_study(path)
    execute.run_study(study, tmp_path / 'serial.csv', execute.SerialExecutor(), progress=False)
    return table.read(tmp_path / 'serial.csv')[1]


def test_trials_spread_over_two_nodes_and_equal_the_serial_run(cluster, tmp_path):
    node = cluster.add_node(1, name='worker')
    try:
        nodes = cluster.wait_nodes(2)
        path = _file(tmp_path, STUDY)
        status, output = _run(cluster, path, tmp_path / 'out')
        assert status == 0, output
        _, rows = table.read(tmp_path / 'out' / 'results.csv')
        assert len(rows) == 6 and all(r['status'] == 'ok' for r in rows), output
        # Each row names the node that ran it: both nodes of the cluster ran trials.
        assert {r['node'] for r in rows} == set(nodes), ([r['node'] for r in rows], nodes)
        assert _numbers(rows) == _numbers(_serial(path, tmp_path))
    finally:
        node.stop()
        cluster.wait_nodes(1)


def test_a_node_killed_mid_study_loses_no_trial(cluster, tmp_path):
    node = cluster.add_node(1, name='doomed')
    try:
        nodes = cluster.wait_nodes(2)
        worker = next(n for n, head in nodes.items() if not head)
        doc = {**STUDY, 'duration': 2.0, 'parameters': {'zeta_o': {'range': [0.1, 1.5], 'scale': 'log'},
                                                        'self_motion_deg': {'range': [-40.0, 60.0]}},
               'sampler': {'kind': 'lhs', 'trials': 30, 'seed': 3}}
        path = _file(tmp_path, doc)
        out = tmp_path / 'out'
        csv = out / 'results.csv'
        p = subprocess.Popen([sys.executable, '-m', 'vsd_study.cli', 'run', str(path), '--address', cluster.address,
                              '-o', str(out), '--no-analysis', '--quiet'], env=cluster.env,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            deadline = time.monotonic() + 240.0
            killed_after = None
            while time.monotonic() < deadline and p.poll() is None:
                rows = table.read(csv)[1] if csv.exists() else []
                if any(r['node'] == worker for r in rows):
                    node.kill()                  # SIGKILL to every process of the node
                    killed_after = len(rows)
                    break
                time.sleep(0.05)
            assert killed_after is not None and killed_after < 30, p.communicate(timeout=60)[0]
            output = p.communicate(timeout=240)[0]
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        assert p.returncode == 0, output
        _, rows = table.read(csv)
        # Every trial finished, once: those in flight on the dead node ran again on the head.
        assert len(rows) == 30 and len({r['key'] for r in rows}) == 30, output
        assert all(r['status'] == 'ok' for r in rows) and 'lost with its worker' not in output, output
        assert {r['node'] for r in rows[killed_after + 2:]} <= {n for n, head in nodes.items() if head}
        assert _numbers(rows) == _numbers(_serial(path, tmp_path))
    finally:
        node.stop()
        cluster.wait_nodes(1)


def test_a_node_that_cannot_import_the_trials_is_one_clear_error(cluster, tmp_path):
    """A node whose Python lacks a wheel the trials need (here a PYTHONPATH entry hides MuJoCo,
    as on a machine where requirements.txt was not installed): the study stops before any
    trial with one message naming the node and what to install, exit 2."""
    broken = tmp_path / 'no_mujoco' / 'mujoco'
    broken.mkdir(parents=True)
    (broken / '__init__.py').write_text('raise ModuleNotFoundError("No module named \'mujoco\'", name="mujoco")\n')
    node = cluster.add_node(1, name='bare', extra_env={'PYTHONPATH': str(broken.parent)})
    try:
        cluster.wait_nodes(2)
        path = _file(tmp_path, STUDY)
        t0 = time.monotonic()
        status, output = _run(cluster, path, tmp_path / 'out')
        assert status == 2, output
        errors = [line for line in output.splitlines() if line.startswith('study: error:')]
        assert len(errors) == 1 and 'Traceback' not in output, output
        assert "cannot import 'mujoco'" in errors[0] and 'requirements.txt' in errors[0], errors[0]
        assert 'rerun' not in output.replace('a rerun alone cannot fix it', ''), output
        assert not (tmp_path / 'out' / 'results.csv').exists(), output       # no trial ran
        assert time.monotonic() - t0 < 200.0
    finally:
        node.stop()
        cluster.wait_nodes(1)


def test_a_driver_without_the_token_is_told_how_to_join(cluster, tmp_path):
    """Token authentication on: a driver without the head's token gets one message saying
    where the token comes from, not Ray's 'Ray did not start'."""
    path = _file(tmp_path, STUDY)
    env = {k: v for k, v in cluster.env.items() if not k.startswith('RAY_AUTH')}
    env['RAY_AUTH_MODE'] = 'disabled'
    r = subprocess.run([sys.executable, '-m', 'vsd_study.cli', 'run', str(path), '--address', cluster.address,
                        '-o', str(tmp_path / 'out'), '--no-analysis', '--quiet'], env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert 'ray get-auth-token' in r.stderr and 'RAY_AUTH_TOKEN' in r.stderr, r.stderr
    # Ray's core logs each refused retry (~20 lines over 20 s) before; the study's is one line, the last.
    errors = [line for line in r.stderr.splitlines() if line.startswith('study: error:')]
    assert len(errors) == 1 and r.stderr.strip().splitlines()[-1] == errors[0], r.stderr
    assert os.environ.get('RAY_AUTH_TOKEN_PATH') != cluster.token_path
