from setuptools import find_packages, setup

package_name = 'pendulum_bag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', ['config/fastdds_long_lease.xml']),
    ],
    install_requires=['setuptools', 'mcap>=1.5', 'mcap-ros2-support', 'zstandard', 'PyYAML'],
    zip_safe=True,
    maintainer='Pendulum stack maintainers',
    maintainer_email='maintainers@pendulum-stack.org',
    description=('MCAP recorder and player in the format of rosbag2, '
                 'and bag tools (info, export, plot, salvage).'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder = pendulum_bag.recorder_node:main',
            'player = pendulum_bag.player_node:main',
            'bag = pendulum_bag.cli:main',
        ],
    },
)
