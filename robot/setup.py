"""ament_python package nav_core_robot; also installs with plain pip (``pip install ./robot``).

colcon puts the console scripts in ``lib/nav_core_robot`` (setup.cfg) so ``ros2 run`` finds
them, and the data files under ``share/nav_core_robot`` where ament's index looks.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "nav_core_robot"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml", "README.md"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools", "numpy>=1.26", "scipy>=1.11", "pyyaml>=6"],
    zip_safe=True,
    maintainer="nav_core team",
    maintainer_email="nav-core@example.org",
    description="ROS 2 Jazzy bridge of nav_core: navigator, sim_bridge, trial_logger",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            f"navigator = {PACKAGE}.navigator:main",
            f"sim_bridge = {PACKAGE}.sim_bridge:main",
            f"trial_logger = {PACKAGE}.trial_logger:main",
        ],
    },
)
