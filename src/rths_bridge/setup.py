from setuptools import find_packages, setup

package_name = 'rths_bridge'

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
    description='Bridge substructure: Euler-Bernoulli beam and FE models, truck loading, impulse-response kernels and the convolution-integral engine.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'truck_response = rths_bridge.nodes.truck_response:main',
            'convolution = rths_bridge.nodes.convolution:main',
        ],
    },
)
