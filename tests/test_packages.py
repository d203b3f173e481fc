"""DESIGN.md §0 holds in the code: who may import whom, package.xml says so, and the ROS-free
modules load without rclpy.

Sim, controller and bag tools stand side by side on the ROS-free core (`vsd_core`) and the
shared ROS plumbing (`vsd_ros`); none imports a peer. The layers above them (the viewer, the
gain study, bringup) may use the packages below them, never the other way round.
"""
import ast
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
from harness import scaled

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SRC = os.path.join(REPO, 'src')
PYTHON_PACKAGES = ['vsd_core', 'vsd_ros', 'vsd_controller', 'vsd_sim', 'vsd_bag', 'vsd_viz',
                   'vsd_study', 'vsd_bringup']
# package -> the vsd packages its modules may import (vsd_msgs: interfaces only).
MAY_USE = {
    'vsd_core': set(),
    'vsd_ros': {'vsd_core', 'vsd_msgs'},     # vsd_msgs: its .msg files the CDR layouts are read from
    'vsd_controller': {'vsd_core', 'vsd_ros', 'vsd_msgs'},
    'vsd_sim': {'vsd_core', 'vsd_ros', 'vsd_msgs'},
    'vsd_bag': {'vsd_core', 'vsd_ros', 'vsd_msgs'},
    'vsd_viz': {'vsd_core', 'vsd_ros', 'vsd_msgs'},
    'vsd_study': {'vsd_core', 'vsd_ros', 'vsd_controller', 'vsd_bag'},   # the runner, the metrics
    'vsd_bringup': {'vsd_core', 'vsd_ros', 'vsd_msgs', 'vsd_controller', 'vsd_sim', 'vsd_bag', 'vsd_study'},
}
# vsd_core is numpy and MuJoCo (and YAML for its description files; ament_index only to find
# the installed config directory).
CORE_THIRD_PARTY = {'numpy', 'mujoco', 'yaml', 'ament_index_python'}
# Imported by the packages' setup.py at build time only (vsd_core/cext.py, the C extensions'
# build helper: setuptools inside its function), never by a node.
BUILD_TIME = {'cext.py': {'setuptools'}}
# Modules that must load without rclpy: the math, the law and its runner, the sim's rules, the
# bag reader and analysis, the study, and the plain-Python parts of vsd_ros.
ROS_FREE = ['vsd_controller.law', 'vsd_controller.fast_law', 'vsd_controller.runner', 'vsd_sim.command_age', 'vsd_sim.commands',
            'vsd_bag.reader', 'vsd_bag.analyze', 'vsd_bag.metrics', 'vsd_bag.figures',
            'vsd_study.trial', 'vsd_study.execute', 'vsd_study.analysis', 'vsd_study.verdict',
            'vsd_ros.params', 'vsd_ros.signals', 'vsd_ros.throttle', 'vsd_ros.cdr', 'vsd_ros.msgdefs',
            'vsd_ros.wire']


def modules(pkg):
    root = os.path.join(SRC, pkg, pkg)
    for dirpath, _, files in os.walk(root):
        for f in files:
            if f.endswith('.py'):
                yield os.path.join(dirpath, f)


def imported(path):
    """Top-level names of every module `path` imports (also inside functions)."""
    tree = ast.parse(open(path).read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name.split('.')[0]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split('.')[0]


def exec_depends(pkg):
    root = ET.parse(os.path.join(SRC, pkg, 'package.xml')).getroot()
    return {e.text for tag in ('depend', 'exec_depend') for e in root.iter(tag)}


def test_the_table_covers_every_python_package():
    found = sorted(d for d in os.listdir(SRC) if os.path.isdir(os.path.join(SRC, d, d)))
    assert found == sorted(PYTHON_PACKAGES)


@pytest.mark.parametrize('pkg', PYTHON_PACKAGES)
def test_a_package_imports_only_what_design_allows_and_declares_it(pkg):
    used = {}
    for path in modules(pkg):
        for name in imported(path):
            if name.startswith('vsd_') and name != pkg:
                used.setdefault(name, []).append(os.path.relpath(path, REPO))
    forbidden = {n: files for n, files in used.items() if n not in MAY_USE[pkg]}
    assert not forbidden, f'{pkg} imports peers DESIGN.md §0 forbids: {forbidden}'
    undeclared = set(used) - exec_depends(pkg)
    assert not undeclared, f'{pkg}/package.xml lacks <exec_depend> for {sorted(undeclared)}'
    extra = {d for d in exec_depends(pkg) if d.startswith('vsd_')} - MAY_USE[pkg]
    assert not extra, f'{pkg}/package.xml depends on {sorted(extra)}, which it may not use'


def test_vsd_core_is_numpy_and_mujoco_only():
    stdlib = set(sys.stdlib_module_names) | {'__future__'}
    for path in modules('vsd_core'):
        third = {n for n in imported(path) if n not in stdlib and n != 'vsd_core'}
        third -= BUILD_TIME.get(os.path.basename(path), set())
        assert third <= CORE_THIRD_PARTY, f'{os.path.relpath(path, REPO)} imports {sorted(third - CORE_THIRD_PARTY)}'


def test_ros_free_modules_load_without_rclpy():
    """In a fresh interpreter: every vsd_core module and the ROS-free modules above, then
    rclpy must not be among the loaded modules (the law, the runner and the study run on Ray
    workers and in notebooks without ROS)."""
    core = sorted('vsd_core.' + os.path.splitext(os.path.basename(p))[0] for p in modules('vsd_core')
                  if not p.endswith('__init__.py'))
    code = ('import importlib, sys\n'
            f'for m in {core + ROS_FREE!r}:\n'
            '    importlib.import_module(m)\n'
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rcl_interfaces')))\n")
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=scaled(120))
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == '[]', f'rclpy loaded by a ROS-free module: {r.stdout}'
