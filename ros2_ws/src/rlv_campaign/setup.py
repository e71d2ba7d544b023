"""Package rlv_campaign (ament_python)."""
from setuptools import find_packages, setup

package_name = 'rlv_campaign'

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
    maintainer='rlv-gnc developers',
    maintainer_email='rlv-gnc@example.org',
    description='Monte Carlo campaigns of the reference closed loop on Dask: dispersions, '
                'case files, results, statistics and reports.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'run_campaign = rlv_campaign.cli:main',
        ],
    },
)
