"""ament_python package slung_experiments (ros2 pkg create layout)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "slung_experiments"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/studies", glob("studies/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="slung developers",
    maintainer_email="slung-dev@example.com",
    description="Studies over many runs: tuning, comparison, plant studies, sweeps, robustness.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
