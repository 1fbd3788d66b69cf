from glob import glob

from setuptools import find_packages, setup

package_name = 'pendulum_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Pendulum stack maintainers',
    maintainer_email='maintainers@pendulum-stack.org',
    description='Experiment parameter files and the experiment orchestrator.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'experiment = pendulum_bringup.experiment:main',
            'figures = pendulum_bringup.figures_cli:main',
            'stack = pendulum_bringup.stack:main',
        ],
    },
)
