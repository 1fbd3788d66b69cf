from setuptools import find_packages, setup

package_name = 'pendulum_common'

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
    maintainer='Pendulum stack maintainers',
    maintainer_email='maintainers@pendulum-stack.org',
    description="What the stack's nodes share: node main, parameters, QoS, timing, wait sets.",
    license='Apache-2.0',
)
