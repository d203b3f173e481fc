from setuptools import find_packages, setup

package_name = 'vsd_ros'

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
    description='ROS plumbing shared by the vsd executables.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'echo = vsd_ros.topic_echo:main',
            'param = vsd_ros.param_dump:main',
        ],
    },
)
