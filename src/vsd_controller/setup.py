import importlib.util
import os

from setuptools import find_packages, setup

package_name = 'vsd_controller'

# The shared build helper of the C extensions (vsd_core/cext.py), loaded by path: it is
# needed before vsd_core is installed.
_spec = importlib.util.spec_from_file_location('vsd_cext', os.path.join(
    os.path.dirname(os.path.abspath(__file__)), '..', 'vsd_core', 'vsd_core', 'cext.py'))
cext = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cext)

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    # Eq. (22) compiled against MuJoCo's C API (vsd_controller.fast_law).
    ext_modules=[cext.extension('vsd_controller._fastlaw', ['vsd_controller/_fastlaw.c'], mujoco=True)],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='vsd maintainers',
    maintainer_email='vsd-maintainers@example.com',
    description='Quaternion virtual spring-damper controller node, goal node and send_goal CLI.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'controller_node = vsd_controller.controller_node:main',
            'goal_node = vsd_controller.goal_node:main',
            'send_goal = vsd_controller.send_goal:main',
        ],
    },
)
