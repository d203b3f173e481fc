from setuptools import find_packages, setup

package_name = 'vsd_controller'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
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
