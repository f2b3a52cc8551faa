"""ament_python package slung_sim (ros2 pkg create layout)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "slung_sim"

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
    description="Plant simulator: drone + slung payload dynamics, attitude, mocap and IMU.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant = slung_sim.nodes.plant:main",
        ],
    },
)
