"""Packaging of edt_tether for colcon (ament_python) and for ``pip install -e``.

Paths are relative to this directory: setuptools runs setup.py from here under both colcon
and pip.
"""

from glob import glob

from setuptools import find_packages, setup
from setuptools.dist import Distribution

package_name = "edt_tether"


class _EditableDataDistribution(Distribution):
    """Lets ``pip install -e`` install data_files too (the ament index marker, share/).

    setuptools' PEP 660 editable_wheel installs data only if the distribution has a
    ``has_data`` method, which it never has (setuptools issue #3399), so an editable install
    silently drops data_files. Regular installs and colcon do not use this method.
    """

    def has_data(self) -> bool:
        return self.has_data_files()


data_files = [
    ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
    ("share/" + package_name, ["package.xml"]),
]
# Default parameter files live in the Python package (package_data below); ROS tools look for
# them under share/, so install them there too.
config_files = sorted(glob(package_name + "/config/*.yaml") + glob("config/*.yaml"))
if config_files:
    data_files.append(("share/" + package_name + "/config", config_files))
# Launch files, shipped scenarios and viewer layouts live in this directory, so that a build of
# the package alone (a release) installs them; the repository's launch_scripts/ links to them.
for share_dir, pattern in (("launch", "launch/*.launch.py"), ("scenarios", "scenarios/*.yaml"),
                           ("rviz", "rviz/*.rviz"), ("foxglove", "foxglove/*.json")):
    files = sorted(glob(pattern))
    if files:
        data_files.append(("share/" + package_name + "/" + share_dir, files))

setup(
    distclass=_EditableDataDistribution,
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    package_data={package_name: ["config/*.yaml"]},
    data_files=data_files,
    install_requires=["setuptools"],
    # colcon test runs pytest only for a package with a pytest test dependency; what it runs: setup.cfg
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    maintainer="EDT flight software",
    maintainer_email="edt@example.com",
    description="Electrodynamic tether model, controllers, actuator model, offline simulator "
    "and ROS 2 nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "edt = edt_tether.cli:main",
            "plant_node = edt_tether.nodes.plant_node:main",
            "controller_node = edt_tether.nodes.controller_node:main",
            "actuator_node = edt_tether.nodes.actuator_node:main",
        ],
    },
)
