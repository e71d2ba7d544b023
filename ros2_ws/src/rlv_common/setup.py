"""Package rlv_common (ament_python)."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'rlv_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # Data files ship inside the Python package too, so the core finds them with
    # importlib.resources whether installed by pip or by colcon.
    package_data={package_name: ['data/*', 'config/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='rlv-gnc developers',
    maintainer_email='rlv-gnc@example.org',
    description=('Shared pieces of the rlv-gnc stack: the control-oriented model (eq. 3), '
                 'parameter files, topic names, QoS and message conversions.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            # ENTRY_POINTS (rlv_common)
        ],
    },
)
