"""ament_python package set-up (see package.xml). ROS itself is not a pip dependency here:
a ROS 2 Jazzy install provides rclpy; a plain venv gets it from requirements.txt."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "wc_vibration"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={PACKAGE: ["templates/*.j2"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml") + glob("config/*.xml") + glob("config/*.json"))),
        (f"share/{PACKAGE}/launch", sorted(glob("launch/*.launch.py"))),
    ],
    install_requires=["setuptools", "numpy", "scipy", "matplotlib", "pyyaml", "jinja2"],
    extras_require={"bags": ["rosbags", "mcap", "zstandard", "lz4"], "study": ["dask[distributed]", "pyarrow", "threadpoolctl"],
                    "lab": ["nptdms", "fastexcel"]},
    zip_safe=True,
    maintainer="wc_vibration maintainers",
    maintainer_email="maintainers@wc-vibration.org",
    description="Real-time 8-DOF occupant-wheelchair vibration model for ROS 2 Jazzy",
    license="Apache-2.0",
    python_requires=">=3.10",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            # through wc_vibration.console: Ctrl-C is one line from the first import on
            "wc-vibration = wc_vibration.console:wc_vibration",
            "vibration_node = wc_vibration.console:vibration_node",
            "bag_replay = wc_vibration.console:bag_replay",
        ],
    },
)
