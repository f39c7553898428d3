from setuptools import find_packages, setup

package_name = 'rths_common'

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
    description='Shared glue of the rths nodes: sandbox, topics, QoS, heartbeats, bag types.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sandbox = rths_common.sandbox:main',
        ],
    },
)
