"""Package rlv_analysis (ament_python)."""
from setuptools import find_packages, setup

package_name = 'rlv_analysis'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # The report template ships inside the Python package, found with importlib.resources
    # whether installed by pip or by colcon.
    package_data={package_name: ['templates/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='rlv-gnc developers',
    maintainer_email='rlv-gnc@example.org',
    description='Experiments above the flight stack: results report, observer comparison, '
                'SISO observer test, trajectory check, bag plots and time series.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            # ENTRY_POINTS (rlv_analysis)
            'plot_bag = rlv_analysis.plot_bag:main',
            'compare_observers = rlv_analysis.compare_observers:main',
            'observer_siso = rlv_analysis.observer_siso:main',
            'make_results = rlv_analysis.make_results:main',
        ],
    },
)
