"""A run's configuration: every node's resolved parameter values, and where a bag keeps them.

ROS-free. ``resolve_run`` resolves a scenario exactly as the nodes will declare it (each node's
parameter table from its package's ``core/config.py``, defaults, then the scenario's values,
range-checked), so a run is validated before anything is started or written. The result travels
with the bag twice: as YAML in the ``custom_data`` of ``metadata.yaml`` (key
``slung_configuration``) and as a latched ``std_msgs/msg/String`` on ``/slung/parameters``.
``slung replay`` and ``slung report`` read it back with ``bag_configuration``.
"""

from __future__ import annotations

import pathlib
from typing import Any, Callable, Iterable

import yaml

from slung_bringup.core.bagio import read_raw, typestore
from slung_bringup.core.scenario import Scenario, check_known
from slung_bringup.core.topics import CUSTOM_DATA_KEY, PARAMETERS_TOPIC, PARAMETERS_TYPE
from slung_control.core.config import (
    MIXER_PARAMETERS,
    MODE_PARAMETER,
    TRAJECTORY_PARAMETERS,
    controller_parameters,
)
from slung_estimation.core.config import ekf_table
from slung_lidar.core.config import TRACKER_PARAMETERS, VLP16_PARAMETERS
from slung_model.parameters import ParamSpec, resolve_parameters
from slung_sim.core.config import PLANT_PARAMETERS

#: Node name → its parameter table, given the node's own values (the controller's depends on
#: its mode).
NODE_TABLES: dict[str, Callable[[dict[str, Any]], list[ParamSpec]]] = {
    "plant": lambda own: list(PLANT_PARAMETERS),
    "controller": lambda own: [MODE_PARAMETER, *controller_parameters(str(own.get("mode", "io")))],
    "mixer": lambda own: list(MIXER_PARAMETERS),
    "trajectory": lambda own: list(TRAJECTORY_PARAMETERS),
    "vlp16": lambda own: list(VLP16_PARAMETERS),
    "tracker": lambda own: list(TRACKER_PARAMETERS),
    "ekf": lambda own: ekf_table(str(own.get("preset", "thesis"))),
}


def node_values(own: dict[str, Any], specs: Iterable[ParamSpec], who: str) -> dict[str, Any]:
    """Return a node's parameter values as it would declare them; unknown names raise."""
    specs = list(specs)
    names = {s.name for s in specs}
    check_known(who, own, names)
    return resolve_parameters(specs, {k: v for k, v in own.items() if k in names}, who)


def resolve_node(scenario: Scenario, name: str) -> dict[str, Any]:
    """Return every parameter value node ``name`` of ``scenario`` will run with."""
    own = scenario.node_parameters(name)
    return node_values(own, NODE_TABLES[name](own), name)


def resolve_run(scenario: Scenario) -> dict[str, Any]:
    """Return the run's configuration: the scenario's settings and each node's values.

    Raises ``ScenarioError`` for a parameter a node does not have and ``ParameterRangeError``
    for a value out of its range: everything a node would refuse at start is refused here.
    """
    return {
        "scenario": {
            "name": scenario.name,
            "description": scenario.description,
            "duration": scenario.duration,
            "seed": scenario.seed,
            "step_time": scenario.step_time,
        },
        "nodes": {name: resolve_node(scenario, name) for name in scenario.nodes},
        "subsurface": scenario.subsurface,
    }


def configuration_yaml(configuration: dict[str, Any]) -> str:
    """Return the configuration as YAML text (what the bag stores)."""
    return yaml.safe_dump(configuration, sort_keys=False)


def bag_configuration(bag: str | pathlib.Path) -> dict[str, Any] | None:
    """Return the configuration a bag carries (metadata.yaml, else its topic), or None."""
    path = pathlib.Path(bag) / "metadata.yaml"
    if path.exists():
        info = yaml.safe_load(path.read_text()).get("rosbag2_bagfile_information", {})
        text = (info.get("custom_data") or {}).get(CUSTOM_DATA_KEY)
        if text:
            return yaml.safe_load(text)

    for topic, msgtype, _, raw in read_raw(pathlib.Path(bag)):
        if topic == PARAMETERS_TOPIC and msgtype == PARAMETERS_TYPE:
            return yaml.safe_load(typestore().deserialize_cdr(raw, msgtype).data)
    return None


def differences(values: dict[str, Any], specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Return the entries of ``values`` that differ from their specs' defaults."""
    defaults = {s.name: s.default for s in specs}
    return {k: v for k, v in values.items() if k in defaults and v != defaults[k]}
