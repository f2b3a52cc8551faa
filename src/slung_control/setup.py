"""ament_python package slung_control (ros2 pkg create layout)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "slung_control"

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
    description="Flight control: fractional operators, IO/FO cascade, SMC, mixer, trajectory.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "controller = slung_control.nodes.controller:main",
            "mixer = slung_control.nodes.mixer:main",
            "trajectory = slung_control.nodes.trajectory:main",
        ],
    },
)
