from glob import glob

from setuptools import find_packages, setup

package_name = 'vsd_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='vsd maintainers',
    maintainer_email='vsd-maintainers@example.com',
    description='Bring-up of the vsd nodes: all in one process, launch file, the demo.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'all_in_one = vsd_bringup.all_in_one:main',
            'demo = vsd_bringup.demo:main',
        ],
    },
)
