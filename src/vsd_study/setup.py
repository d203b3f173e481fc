from glob import glob

from setuptools import find_packages, setup

package_name = 'vsd_study'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # The committed study results (docs/study/<name>/results.csv + the study file it ran),
        # so an installed demo reads the measured regions from share/vsd_study/study/<name>.
        # fig2 for the demo's overshoot verdict, the shipped arms' for its per-arm rows.
        *[('share/' + package_name + '/study/' + name, sorted(glob(f'../../docs/study/{name}/*.csv')
                                                               + glob(f'../../docs/study/{name}/*.yaml')))
          for name in ('fig2', 'gen3', 'iiwa14', 'panda')],
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='vsd maintainers',
    maintainer_email='vsd-maintainers@example.com',
    description='Gain studies of the vsd law on Ray (ROS-free).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'study = vsd_study.cli:main',
        ],
    },
)
