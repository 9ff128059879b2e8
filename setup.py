"""wing_sim: ament_python package, also pip-installable into a plain venv (see README.md)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "wing_sim"
ROS_REQUIREMENTS = ["ros-jazzy-rclpy[fastrtps]", "ros-jazzy-common-interfaces"]

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Nonlinear aeroelastic simulator of high-aspect-ratio wings, with a real-time ROS 2 node",
    license="Apache-2.0",
    python_requires=">=3.10",
    # wing_sim, wing_sim.aero, wing_sim.cli and wing_sim_msgs_py (found, so a sub-package
    # that does not exist yet does not break the install).
    packages=find_packages(include=["wing_sim", "wing_sim.*", "wing_sim_msgs_py", "wing_sim_msgs_py.*"])
    + ["wing_sim.config"],
    # config/ (the node's parameter file, the preset wings) as package data of wing_sim.config, found
    # through the import system in any install (wing_sim/presets.py), and as ROS share/ data files
    package_dir={"wing_sim.config": "config"},
    package_data={"wing_sim.config": ["*.yaml", "wings/*.yaml", "controllers/*.npz", "controllers/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
        (f"share/{PACKAGE}/config/wings", sorted(glob("config/wings/*.yaml"))),
        (f"share/{PACKAGE}/config/controllers", sorted(glob("config/controllers/*"))),
        (f"share/{PACKAGE}/launch", sorted(glob("launch/*.launch.py"))),
    ],
    install_requires=[
        "numpy",
        "scipy",
        "pyyaml",
        "matplotlib",
        "rerun-sdk==0.41.*",
        "rosbags",
        "mcap",
        "mcap-ros2-support",
        "numba",
        "tqdm",            # progress bars of the long offline runs (wing-sim)
        "dask[distributed]",  # the study runner (wing_sim.studies): LocalCluster or an existing scheduler
        "pyarrow",         # study tables in Parquet (also a dependency of rerun-sdk)
        "control",  # python-control: LQG design and margins (wing_sim.control); scipy solvers without slycot
    ],
    # rclpy and the messages come from the ros-jazzy wheels (requirements-ros.txt), or from a
    # sourced ROS install under colcon, so they are an extra rather than a hard requirement.
    extras_require={"ros": ROS_REQUIREMENTS, "test": ["pytest", "pytest-timeout", "ruff"]},
    zip_safe=True,
    entry_points={
        "console_scripts": [
            "wing-sim = wing_sim.cli.main:main",
            "wing_sim_node = wing_sim.ros.node:main",
            "wing_sim_recorder = wing_sim.ros.recorder:main",
            "wing_sim_demo = wing_sim.ros.demo:main",
            "wing_sim_controller = wing_sim.ros.controller:main",
        ],
    },
)
