"""ament_python package slung_bringup (ros2 pkg create layout)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "slung_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.xml")),
        (f"share/{PACKAGE}/scenarios", glob("scenarios/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="slung developers",
    maintainer_email="slung-dev@example.com",
    description="Runs the graph: scenarios, runner, container, recorder, player, live view.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = slung_bringup.nodes.recorder:main",
            "player = slung_bringup.nodes.player:main",
            "container = slung_bringup.container:main",
            "live = slung_bringup.nodes.live:main",
        ],
    },
)
