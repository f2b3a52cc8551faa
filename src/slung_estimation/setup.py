"""ament_python package slung_estimation (ros2 pkg create layout)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "slung_estimation"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="slung developers",
    maintainer_email="slung-dev@example.com",
    description="EKF of drone and payload (thesis eq. 4.28; pendulum rig eq. 4.17), its node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "ekf = slung_estimation.nodes.ekf:main",
        ],
    },
)
