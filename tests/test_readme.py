"""The README tells the truth: generated sections current, commands and executables real."""
import os
import re
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
README = open(os.path.join(REPO, 'README.md')).read()


def test_generated_sections_are_current():
    r = subprocess.run([sys.executable, os.path.join(REPO, 'scripts', 'update_readme.py'), '--check'],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_two_setup_commands_come_first():
    first_block = README.split('```')[1]
    assert first_block.split()[:2] == ['sh', 'make'] and 'make demo' in first_block and 'make test' in first_block
    makefile = open(os.path.join(REPO, 'Makefile')).read()
    for target in re.findall(r'`make (\w+)', README) + re.findall(r'^make (\w+)', README, re.M):
        assert re.search(rf'^{target}:', makefile, re.M), f'README uses make {target}, Makefile lacks it'


def test_every_vsd_run_command_names_a_real_executable():
    install = os.path.join(REPO, 'ros2_ws', 'install')
    used = set(re.findall(r'(?:vsd-run|ros2 run) (vsd_\w+) (\w+)', README))
    assert len(used) >= 8
    for pkg, exe in used:
        assert os.access(os.path.join(install, pkg, 'lib', pkg, exe), os.X_OK), (pkg, exe)


def test_config_files_the_readme_names_exist():
    for name in set(re.findall(r'config/([\w.]+\.yaml)', README)):
        assert os.path.exists(os.path.join(REPO, 'config', name)), name
