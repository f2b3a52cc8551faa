"""ament_python package slung_survey (ros2 pkg create layout)."""

from setuptools import find_packages, setup

PACKAGE = "slung_survey"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="slung developers",
    maintainer_email="slung-dev@example.com",
    description="The GPR survey: plan a survey scenario, its traces, their formats, geodesy.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
