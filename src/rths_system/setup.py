from setuptools import find_packages, setup

package_name = 'rths_system'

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
    maintainer='rths maintainers',
    maintainer_email='rths@example.org',
    description='Scenarios, off-line closed loop, graph launch in a loopback sandbox, latency monitor, bag recorder, inspection and post-processing.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'latency_monitor = rths_system.nodes.latency_monitor:main',
            'recorder = rths_system.nodes.recorder:main',
            'rths = rths_system.cli:main',
        ],
    },
)
