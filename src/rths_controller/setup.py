from setuptools import find_packages, setup

package_name = 'rths_controller'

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
    description='LQG primary controller and over-driven/back-driven clipped-optimal secondary controller for MR dampers.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'controller = rths_controller.nodes.controller:main',
        ],
    },
)
