"""tf and markers in every bag, checked from the bag alone (no code of the recorder's)."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from scipy.spatial.transform import Rotation

from slung_bringup.core.bagio import BagWriter, read_raw
from slung_bringup.core.reindex import reindex
from slung_bringup.core.scene import ellipsoid
from slung_bringup.core.topics import CUSTOM_DATA_KEY, PARAMETERS_TOPIC
from slung_cli.main import main as slung
from slung_model.parameters import default

GROUND = 0.0
BOX_HEIGHT = default("box_size")[2]  # the run flies the default payload box


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("scene") / "run"
    assert (
        slung(["run", "thesis_step", "--composed", "--set", "duration=2", "--out", str(out)]) == 0
    )
    return out / "bag"


def _transforms(reader, topic):
    """Return {child: (stamps [ns], translations, rotations)} of a tf topic, parent map/base."""
    found: dict[str, list] = {}
    for c, _, raw in reader.messages([c for c in reader.connections if c.topic == topic]):
        assert c.msgtype == "tf2_msgs/msg/TFMessage"
        for t in reader.deserialize(raw, c.msgtype).transforms:
            stamp = t.header.stamp.sec * 10**9 + t.header.stamp.nanosec
            tr, q = t.transform.translation, t.transform.rotation
            found.setdefault(t.child_frame_id, []).append(
                (t.header.frame_id, stamp, (tr.x, tr.y, tr.z), (q.x, q.y, q.z, q.w))
            )
    return found


def test_composing_the_bags_transforms_puts_the_payload_returns_on_the_payload(run):
    with AnyReader([run]) as reader:
        static = _transforms(reader, "/tf_static")
        moving = _transforms(reader, "/tf")
        [(parent, _, t_bl, q_bl)] = static["lidar_link"]
        assert parent == "base_link"
        base = moving["base_link"]
        assert {row[0] for row in base} == {"map"}
        base_stamps = np.array([row[1] for row in base])
        payload = {row[1]: np.array(row[2]) for row in moving["payload"]}
        clouds = [c for c in reader.connections if c.topic == "/slung/lidar/points"]
        scans = 0
        for c, _, raw in reader.messages(clouds):
            cloud = reader.deserialize(raw, c.msgtype)
            records = np.frombuffer(
                cloud.data.tobytes(),
                dtype=np.dtype(
                    {
                        "names": ["x", "y", "z", "t"],
                        "formats": ["<f4", "<f4", "<f4", "<f4"],
                        "offsets": [
                            next(f.offset for f in cloud.fields if f.name == n)
                            for n in ("x", "y", "z", "time")
                        ],
                        "itemsize": cloud.point_step,
                    }
                ),
            )
            stamp = cloud.header.stamp.sec * 10**9 + cloud.header.stamp.nanosec
            in_lidar = np.stack([records["x"], records["y"], records["z"]], axis=1)
            in_base = Rotation.from_quat(q_bl).apply(in_lidar) + t_bl
            times = stamp + (records["t"].astype(float) * 1e9).astype(np.int64)
            nearest = np.clip(np.searchsorted(base_stamps, times), 0, len(base) - 1)
            in_map = np.empty_like(in_base)
            for k in np.unique(nearest):
                rows = nearest == k
                _, _, t_mb, q_mb = base[k]
                in_map[rows] = Rotation.from_quat(q_mb).apply(in_base[rows]) + t_mb
            above = in_map[in_map[:, 2] > GROUND + 0.05]  # the ground's returns are at z = 0
            truth = payload[min(payload, key=lambda s: abs(s - (stamp + 50_000_000)))]
            assert len(above) > 20
            centroid = above.mean(axis=0)
            assert np.linalg.norm(centroid[:2] - truth[:2]) < 0.03  # horizontally within 3 cm
            assert abs(centroid[2] - (truth[2] + BOX_HEIGHT / 2)) < 0.03  # on the box's top face
            scans += 1
        assert scans >= 19


def test_markers_show_box_cable_setpoint_and_estimate(run):
    with AnyReader([run]) as reader:
        [c] = [c for c in reader.connections if c.topic == "/slung/scene/markers"]
        assert c.msgtype == "visualization_msgs/msg/MarkerArray" and c.msgcount >= 30
        last = None
        for _, _, raw in reader.messages([c]):
            last = reader.deserialize(raw, c.msgtype)
        kinds = {m.text: m.type for m in last.markers}
    assert kinds == {"payload": 1, "cable": 5, "setpoint": 2, "estimate": 2}
    assert [m.text for m in last.markers] == ["payload", "cable", "setpoint", "estimate"]


def test_the_ellipsoid_has_the_covariances_axes_and_two_sigma_diameters():
    R = Rotation.from_euler("zyx", [0.4, -0.3, 0.2]).as_matrix()
    covariance = R @ np.diag([0.01**2, 0.03**2, 0.02**2]) @ R.T
    (w, x, y, z), diameters = ellipsoid(np.zeros(3), covariance)
    axes = Rotation.from_quat([x, y, z, w]).as_matrix()
    assert np.allclose(sorted(diameters), [0.02, 0.04, 0.06])
    for i, d in enumerate(diameters):  # each axis is an eigenvector with variance (d/2)²
        assert np.allclose(covariance @ axes[:, i], (d / 2) ** 2 * axes[:, i], atol=1e-12)


def test_reindex_gives_a_bag_without_tf_its_scene(run, tmp_path):
    bare = tmp_path / "bare"
    writer = BagWriter(bare)
    for topic, msgtype, log_ns, raw in read_raw(run):
        if topic in ("/tf", "/tf_static", "/slung/scene/markers"):
            continue
        if topic not in writer.counts:
            writer.add_topic(topic, msgtype)
        writer.write(topic, log_ns, raw)
    writer.close()
    reindex(pathlib.Path(bare), CUSTOM_DATA_KEY, PARAMETERS_TOPIC)
    with AnyReader([bare]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/tf"] == counts["/slung/state"] and counts["/tf_static"] == 1


def test_the_report_links_an_animation_of_the_whole_run(run):
    from PIL import Image

    out = run.parent
    assert "![animation](animation.gif)" in (out / "report.md").read_text()
    with Image.open(out / "animation.gif") as movie:
        assert movie.n_frames == 11  # 2 s of sim, a frame every 0.2 s, both ends
        movie.seek(movie.n_frames - 1)
        frame = np.asarray(movie.convert("RGB"), dtype=float)
    assert frame.std() > 5  # drawn, not blank


def test_over_uneven_ground_the_terrain_grid_lies_on_it_and_comes_when_the_drone_moves():
    from types import SimpleNamespace

    from slung_bringup.core.scene import SceneState
    from slung_model.terrain import Terrain

    terrain = Terrain(slope=(0.1, 0.0), mounds=((1.0, 0.0, 0.3, 1.0),))
    scene = SceneState(default("box_size"), 1.0, terrain)

    def state(x: float):
        point = SimpleNamespace(x=x, y=0.0, z=2.0)
        return SimpleNamespace(
            header=SimpleNamespace(stamp=SimpleNamespace(sec=0, nanosec=0)),
            drone_position=point,
            drone_orientation=SimpleNamespace(w=1.0, x=0.0, y=0.0, z=0.0),
            payload_position=SimpleNamespace(x=x, y=0.0, z=1.0),
            cable_slack=False,
        )

    def grids():
        return [m for m in scene.markers() if m.name == "terrain"]

    scene.on_state(state(0.0))
    first = grids()
    assert len(first) == 1 and first[0].namespace == "terrain"
    points = np.array(first[0].points)
    assert len(points) > 500
    assert points[:, 2] == pytest.approx(terrain.height_at(points[:, 0], points[:, 1]), abs=1e-12)
    assert np.ptp(points[:, 0]) == pytest.approx(6.0) and np.ptp(points[:, 1]) == pytest.approx(
        6.0
    )
    scene.on_state(state(0.1))
    assert grids() == []  # the same cell: the grid sent persists
    scene.on_state(state(0.6))
    assert len(grids()) == 1  # another cell: the grid around it


def test_the_live_view_sends_a_pipe_as_a_foxglove_cylinder():
    """foxglove-sdk's messages expose only their encoding and repr: the repr is read here."""
    from slung_bringup.core.scene import Marker
    from slung_bringup.nodes.live import scene_update

    pipe = Marker("pipe1", "cylinder", (2.0, 1.0, -0.4), (0.5, -0.5, 0.5, 0.5), (0.1, 0.1, 8.0))
    text = repr(scene_update([pipe], 0))
    assert 'id: "pipe1"' in text and "cubes: [], spheres: []" in text
    cylinder = text[text.index("cylinders: [CylinderPrimitive") :]
    assert "position: Some(Vector3 { x: 2.0, y: 1.0, z: -0.4 })" in cylinder
    assert "size: Some(Vector3 { x: 0.1, y: 0.1, z: 8.0 })" in cylinder
    assert "bottom_scale: 1.0, top_scale: 1.0" in cylinder
