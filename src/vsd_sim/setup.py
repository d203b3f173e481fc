import importlib.util
import os

from setuptools import find_packages, setup

# The shared build helper of the C extensions (issue 21), loaded by path: vsd_core is a sibling.
_here = os.path.dirname(os.path.abspath(__file__))
_spec = importlib.util.spec_from_file_location(
    'vsd_cext', os.path.join(_here, '..', 'vsd_core', 'vsd_core', 'cext.py'))
cext = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cext)

package_name = 'vsd_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    ext_modules=[cext.extension('vsd_sim._step', ['vsd_sim/_step.c'], mujoco=True)],
    zip_safe=False,
    maintainer='vsd maintainers',
    maintainer_email='vsd-maintainers@example.com',
    description='MuJoCo simulation node of the vsd arm.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sim_node = vsd_sim.sim_node:main',
        ],
    },
)
