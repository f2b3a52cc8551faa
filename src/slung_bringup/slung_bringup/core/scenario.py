"""Scenarios: YAML files describing a run, ``--set`` overrides, per-node parameters. ROS-free.

A scenario names its nodes and their parameters. Physical quantities that several nodes model
(``SHARED_QUANTITIES``) have one name everywhere: their value is the plant's, unless a node's
section sets it explicitly (a deliberately wrong model). ``seed`` reseeds every noise source:
each node with a ``seed`` parameter gets ``seed + its offset``.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
import pathlib
from typing import Any

import yaml

from slung_bringup.core.planned_survey import SECTION, SurveySectionError, expand_survey
from slung_control.core.law import ControllerConfig
from slung_estimation.core.settings import EstimatorConfig
from slung_model.parameters import ParameterRangeError, default, nearest
from slung_model.subsurface import subsurface_from_dict
from slung_model.terrain import TERRAIN_PARAMETERS
from slung_sim.core.gnss import GnssConfig
from slung_sim.core.simulation import SensorConfig

#: Node name → (package, executable, module:Class). The executable is what ``ros2 run`` starts.
NODES: dict[str, tuple[str, str, str]] = {
    "plant": ("slung_sim", "plant", "slung_sim.nodes.plant:PlantNode"),
    "controller": ("slung_control", "controller", "slung_control.nodes.controller:ControllerNode"),
    "mixer": ("slung_control", "mixer", "slung_control.nodes.mixer:MixerNode"),
    "trajectory": ("slung_control", "trajectory", "slung_control.nodes.trajectory:TrajectoryNode"),
    "vlp16": ("slung_lidar", "vlp16", "slung_lidar.nodes.vlp16:Vlp16Node"),
    "tracker": ("slung_lidar", "tracker", "slung_lidar.nodes.tracker:TrackerNode"),
    "ekf": ("slung_estimation", "ekf", "slung_estimation.nodes.ekf:EkfNode"),
}
SEED_OFFSETS = {"plant": 0, "vlp16": 1, "tracker": 2, "ekf": 3}
#: The nodes that read their clock (sim-time timers, ``now()``) and so run with ``use_sim_time``.
#: The others work on message stamps alone, so they are spared /clock (in rclpy a Python callback
#: per subscribing node at every tick). The recorder, which stamps the bag with its sim-time
#: clock, is a reader too. ``test_architecture`` checks the list.
CLOCK_READERS = ("controller", "trajectory", "recorder")
SHARED_QUANTITIES = (
    "cable_length",
    "drone_mass",
    "payload_mass",
    "gravity",
    "kf",
    "kt",
    "l_roll",
    "l_pitch",
    "inertia_x",
    "inertia_y",
    "inertia_z",
    "control_rate",
    *TERRAIN_PARAMETERS,
    "box_size",
    "sensing",
    "datum",
)
#: The nodes that model the VLP-16's scan timing (``rpm``; the vlp16 section's value).
LIDAR_READERS = ("tracker", "ekf")
TOP_LEVEL = ("duration", "seed", "description", "step_time", "name")


class ScenarioError(ValueError):
    """A scenario file or an override is invalid; the message says which key."""


#: Names ``Scenario.node_parameters`` hands to every node, whether it declares them or not.
INJECTED = set(SHARED_QUANTITIES) | {"seed", "duration", "use_sim_time"}


def check_known(node: str, given: dict[str, Any], declared) -> None:
    """Raise ``ScenarioError`` for a parameter ``node`` does not declare (ROS would ignore it)."""
    unknown = sorted(k for k in given if k not in declared and k not in INJECTED)
    if unknown:
        raise ScenarioError(
            f"node '{node}' has no parameter(s) {', '.join(unknown)}"
            f"{nearest(unknown[0], declared)} (its parameters: {', '.join(sorted(declared))})"
        )


@dataclass
class Scenario:
    """A resolved scenario: its name, duration, seed, nodes and each node's parameters."""

    name: str
    duration: float
    seed: int = 0
    description: str = ""
    step_time: float = 5.0
    nodes: dict[str, dict[str, Any]] = field(default_factory=dict)
    # the ``subsurface:`` section as validated (``slung_model.subsurface``)
    subsurface: dict[str, Any] = field(default_factory=dict)

    def node_parameters(self, node: str) -> dict[str, Any]:
        """Parameters of ``node`` with the shared quantities and the seed resolved."""
        own = dict(self.nodes.get(node, {}))
        plant = self.nodes.get("plant", {})
        for quantity in SHARED_QUANTITIES:
            if quantity in plant and quantity not in own:
                own[quantity] = plant[quantity]
        lidar = self.nodes.get("vlp16", {})
        if node in LIDAR_READERS and "rpm" in lidar:  # the sensor's head speed is the VLP-16's
            own.setdefault("rpm", lidar["rpm"])
        if node in SEED_OFFSETS:
            own["seed"] = int(self.seed) + SEED_OFFSETS[node]
        if node in ("vlp16", "tracker"):
            # their first clouds / detections wait for the recorder and the next node to match
            own.setdefault(
                "wait_for_subscribers",
                1 + (("tracker" if node == "vlp16" else "ekf") in self.nodes),
            )
        if node == "plant":
            own["duration"] = float(self.duration)
            # the run's recorder (and the VLP-16) must see the first state: hold the first step
            own.setdefault("wait_for_subscribers", 1 + ("vlp16" in self.nodes))
            # ... and every reader of the poses (the recorder, controller, EKF) has matched;
            # outdoors the GNSS fixes' (the recorder, the EKF: the controller flies on its state)
            readers = ("ekf",) if self.outdoor else ("controller", "ekf")
            own.setdefault("wait_for_pose_subscribers", 1 + sum(n in self.nodes for n in readers))
            # ... and the recorder may not fall behind more than this (nothing lost, the
            # sensing chain's latency bounded in sim time)
            own.setdefault("max_lead", 0.5)
        own["use_sim_time"] = node in CLOCK_READERS
        return own

    @property
    def outdoor(self) -> bool:
        """Whether the drone flies on GNSS and the EKF's state (``sensing: outdoor``)."""
        return outdoor(self.nodes)

    @property
    def lockstep(self) -> bool:
        """Whether the plant runs in lockstep (else free-running: sensor streams best effort)."""
        return bool(self.nodes.get("plant", {}).get("lockstep", True))

    @property
    def controller_mode(self) -> str:
        """The controller's mode (io | fo | smc)."""
        if "controller" not in self.nodes:
            return "none"
        return str(self.nodes["controller"].get("mode", "io"))


def share_dirs(package: str, *parts: str) -> list[pathlib.Path]:
    """Return ``share/<package>/<parts>`` (ament index), then ``src/<package>/<parts>``.

    The source tree's copy serves a checkout used without ``make build``.
    """
    dirs = []
    try:
        from ament_index_python.packages import get_package_share_directory

        dirs.append(pathlib.Path(get_package_share_directory(package), *parts))
    except Exception:  # noqa: BLE001 - not installed: fall back to the source tree
        pass
    dirs.append(pathlib.Path(__file__).resolve().parents[3] / package / pathlib.Path(*parts))
    return dirs


def scenario_dirs() -> list[pathlib.Path]:
    """Where scenario files are looked up: the installed share directory, then the source tree."""
    return share_dirs("slung_bringup", "scenarios")


def find_scenario(name_or_path: str) -> pathlib.Path:
    """Path of a scenario given its name (``thesis_step``) or a YAML path."""
    path = pathlib.Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        if path.is_file():
            return path
        raise ScenarioError(f"no such scenario file: {path}")
    for directory in scenario_dirs():
        candidate = directory / f"{name_or_path}.yaml"
        if candidate.exists():
            return candidate
    known = sorted({p.stem for d in scenario_dirs() if d.exists() for p in d.glob("*.yaml")})
    raise ScenarioError(
        f"unknown scenario '{name_or_path}'{nearest(name_or_path, known)} (known: "
        f"{', '.join(known)}; or a path to a .yaml file)"
    )


def parse_override(text: str) -> tuple[str, Any]:
    """``key=value`` with a YAML value (``plant.cable_length=1.5``, ``controller.mode=fo``)."""
    if "=" not in text:
        raise ScenarioError(f"override '{text}' must read key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ScenarioError(f"override '{text}' has no key")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"override '{text}': value is not valid YAML: {exc}") from exc
    return key, _numbers(value)


def _numbers(value: Any) -> Any:
    """YAML 1.1 reads ``1e-3`` (no dot) as a string: take such strings as the numbers they are."""
    if isinstance(value, list):
        return [_numbers(v) for v in value]
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def load_scenario(name_or_path: str, overrides: list[str] | None = None) -> Scenario:
    """Load a scenario file and apply ``key=value`` overrides."""
    path = find_scenario(name_or_path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}: not valid YAML: {exc}") from exc
    return scenario_from_dict(data, overrides or [], default_name=path.stem)


#: The EKF's lag a controller flying on its estimate brings when the scenario sets none [s]: below
#: the default ``estimate_delay`` (0.1 s) less a pose period, as ``payload_step`` sets it.
ESTIMATE_LOOP_LAG = 0.03


#: Outdoors the EKF holds back this much more than the GNSS latency, so no fix comes late [s].
GNSS_LAG_MARGIN = 0.02
#: Outdoors the controller flies on estimates this old [s]: a LiDAR sweep (0.1 s) that may start
#: anywhere between two states, and the EKF's lag behind it. At one sweep (the lab's 0.1 s) a
#: sweep that began between two states held the loop forever.
OUTDOOR_ESTIMATE_DELAY = 0.15
#: Outdoors the drone filter is corrected at the EKF's estimate rate, 10 Hz alone in a GNSS
#: outage (the LiDAR's), and carried on the accelerometer between: a failsafe only after five
#: estimates missed [s]. The lab's 0.1 s failed safe in the first outage, an estimate 0.1 s late.
OUTDOOR_POSE_TIMEOUT = 0.5


def outdoor(nodes: dict[str, dict[str, Any]]) -> bool:
    """Whether the scenario's drone is located by GNSS (``sensing: outdoor``)."""
    return nodes.get("plant", {}).get("sensing", default("sensing")) == "outdoor"


def waits_for_estimates(nodes: dict[str, dict[str, Any]]) -> bool:
    """Whether a lockstep controller flies on the EKF (lqi, terrain following, outdoors)."""
    controller = nodes.get("controller", {})
    waits = (
        controller.get("mode") == "lqi"
        or controller.get("height_reference") == "ground"
        or (outdoor(nodes) and "controller" in nodes)
    )
    lockstep = controller.get("lockstep", True) and nodes.get("plant", {}).get("lockstep", True)
    return bool(waits and lockstep)


def bring_estimate_lag(nodes: dict[str, dict[str, Any]]) -> None:
    """Give the EKF ``ESTIMATE_LOOP_LAG`` when the controller waits on it and no lag is set.

    So one word (``--set controller.mode=lqi``) is enough on a scenario made for another law.
    """
    if "ekf" in nodes and outdoor(nodes):
        # the filter that flies the drone outdoors: with the wind's forces among its states
        nodes["ekf"].setdefault("preset", "outdoor")
        nodes["ekf"].setdefault("lag", gnss_latency(nodes) + GNSS_LAG_MARGIN)
        if "controller" in nodes:
            nodes["controller"].setdefault("estimate_delay", OUTDOOR_ESTIMATE_DELAY)
            nodes["controller"].setdefault("pose_timeout", OUTDOOR_POSE_TIMEOUT)
    if waits_for_estimates(nodes) and "ekf" in nodes and "lag" not in nodes["ekf"]:
        nodes["ekf"]["lag"] = ESTIMATE_LOOP_LAG


def gnss_latency(nodes: dict[str, dict[str, Any]]) -> float:
    """Return the plant's GNSS latency [s] (its parameter, or the receiver's default)."""
    return float(nodes.get("plant", {}).get("gnss_latency", GnssConfig.latency))


def check_estimate_loop(nodes: dict[str, dict[str, Any]]) -> None:
    """Refuse a lockstep controller on the EKF (lqi, terrain following) that would wait forever.

    Its step at t waits for every estimate stamped up to t − ``estimate_delay``: that needs an
    EKF, a delay of at least one LiDAR scan (a sweep's detection exists only once it is over) and
    an EKF ``lag`` below the delay less a pose period (the EKF holds back what is newer than its
    newest input less ``lag``).
    """
    if not waits_for_estimates(nodes):
        return
    controller = nodes["controller"]
    if "ekf" not in nodes:
        raise ScenarioError(
            "controller mode 'lqi', height_reference 'ground' and sensing 'outdoor' fly on the "
            "EKF's estimate: add the ekf node"
        )
    delay = float(controller.get("estimate_delay", ControllerConfig.estimate_delay))
    scan = 60.0 / float(nodes.get("vlp16", {}).get("rpm", default("rpm")))
    lag = float(nodes["ekf"].get("lag", EstimatorConfig.lag))
    pose = 1.0 / float(nodes.get("plant", {}).get("mocap_rate", SensorConfig.mocap_rate))
    if delay < scan - 1e-9:
        raise ScenarioError(
            f"controller.estimate_delay {delay} s is shorter than a LiDAR scan ({scan:.3f} s): "
            "the controller would wait for a sweep still in the future"
        )
    if outdoor(nodes):
        check_gnss_loop(delay, lag, gnss_latency(nodes))
        return
    if lag + pose >= delay:
        raise ScenarioError(
            f"ekf.lag {lag} s + a pose period ({pose:.3f} s) must stay below "
            f"controller.estimate_delay ({delay} s), or the controller waits for estimates the "
            "EKF holds back: e.g. --set ekf.lag=0.03 (scenario payload_step)"
        )


def check_gnss_loop(delay: float, lag: float, latency: float) -> None:
    """Refuse an outdoor loop whose EKF drops the fixes as late or holds the controller forever.

    A fix reaches the EKF ``latency`` after its stamp: a ``lag`` not above it makes every fix
    late. The controller's step at t waits for the EKF's progress to t − ``estimate_delay``,
    which trails the inputs by ``lag``: the delay must exceed it.
    """
    if lag <= latency:
        raise ScenarioError(
            f"ekf.lag {lag} s must exceed the GNSS latency ({latency} s), or every fix comes late "
            f"(e.g. --set ekf.lag={latency + GNSS_LAG_MARGIN:g})"
        )
    if lag + CONTROL_PERIOD_MARGIN >= delay:
        raise ScenarioError(
            f"ekf.lag {lag} s must stay below controller.estimate_delay ({delay} s) outdoors, or "
            "the controller waits for estimates the EKF holds back"
        )


#: What the EKF's progress may trail its newest input by beyond ``lag`` [s] (a step or so).
CONTROL_PERIOD_MARGIN = 0.005


def with_overrides(data: dict, overrides: list[str]) -> dict:
    """Return a copy of a scenario mapping with ``key=value`` overrides applied (not validated).

    ``node.param`` sets one node's parameter, a shared quantity every node's, a top-level key
    the scenario's.
    """
    data = copy.deepcopy(data)
    nodes = data.get("nodes") or {}
    if not isinstance(nodes, dict):
        raise ScenarioError("'nodes' must map node names to parameter mappings")
    for name, params in list(nodes.items()):
        if name not in NODES:
            raise ScenarioError(f"unknown node '{name}' (known: {', '.join(NODES)})")
        nodes[name] = dict(params or {})
    data["nodes"] = nodes
    for text in overrides:
        key, value = parse_override(text)
        if "." in key:
            node, param = key.split(".", 1)
            if node == SECTION and isinstance(data.get(SECTION), dict):
                data[SECTION][param] = value  # the plan's own field: expanded after
                continue
            if node not in nodes:
                raise ScenarioError(
                    f"override '{text}': node '{node}' is not in this scenario"
                    f"{nearest(node, nodes)} (nodes: {', '.join(nodes)})"
                )
            nodes[node][param] = value
        elif key in TOP_LEVEL:
            data[key] = value
        elif key in SHARED_QUANTITIES:
            for params in nodes.values():
                params[key] = value
        else:
            raise ScenarioError(
                f"override '{text}': '{key}' is neither <node>.<parameter>, a shared quantity "
                f"({', '.join(SHARED_QUANTITIES)}) nor one of {', '.join(TOP_LEVEL)}"
                f"{nearest(key, (*SHARED_QUANTITIES, *TOP_LEVEL))}"
            )
    return data


def scenario_from_dict(
    data: dict, overrides: list[str], default_name: str = "scenario"
) -> Scenario:
    """Validate a scenario mapping and apply overrides."""
    data = with_overrides(data, overrides)
    try:
        data = expand_survey(data)
    except SurveySectionError as exc:
        raise ScenarioError(str(exc)) from exc
    nodes = data["nodes"]
    for name in [n for n, params in nodes.items() if params.pop("enabled", True) is False]:
        del nodes[name]  # `--set vlp16.enabled=false` leaves a node out
    try:
        duration = float(data.get("duration", 10.0))
        step_time = float(data.get("step_time", 5.0))
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"'duration' and 'step_time' must be numbers: {exc}") from exc
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ScenarioError(f"'seed' must be an integer, got {seed!r} (e.g. --set seed=3)")
    if not duration > 0:
        raise ScenarioError(f"'duration' must be > 0, got {duration}")
    bring_estimate_lag(nodes)
    check_estimate_loop(nodes)
    try:
        subsurface = subsurface_from_dict(data.get("subsurface")).to_dict()
    except ParameterRangeError as exc:
        raise ScenarioError(str(exc)) from exc
    return Scenario(
        name=str(data.get("name", default_name)),
        duration=duration,
        seed=seed,
        description=str(data.get("description", "")),
        step_time=step_time,
        nodes=nodes,
        subsurface=subsurface,
    )
