"""``slung bag reindex``: a bag whose writer was killed, made whole again, ROS-free.

Apart from ``bagio`` because a rebuilt bag without ``/tf`` gets its scene (``scene``) from its
states, and the scene writes through ``bagio``.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import tempfile
from typing import NamedTuple

import yaml

from slung_bringup.core.bagio import BagDamaged, BagWriter, stream_records, typestore
from slung_bringup.core.scene import TF_TOPIC, SceneWriter, scene_model, source_kind


def _scene_values(writer: BagWriter, custom_data_key: str) -> dict:
    """Return the scene values of the rebuilt bag's configuration (none without one)."""
    text = writer.custom_data.get(custom_data_key, "")
    return scene_model(yaml.safe_load(text) or {}) if text else {}


class Reindexed(NamedTuple):
    """What a rebuilt bag holds: the messages read back, and all it holds with the scene."""

    recovered: int
    written: int

    def __str__(self) -> str:
        added = self.written - self.recovered
        scene = f", {added} scene messages made from the states" if added else ""
        return f"{self.recovered} messages recovered{scene}: {self.written} in the bag"


def reindex(bag: pathlib.Path, custom_data_key: str, configuration_topic: str) -> Reindexed:
    """Rebuild a bag whose writer was killed: a complete MCAP and its ``metadata.yaml``.

    As ``ros2 bag reindex`` does, the bag is made readable again; because a killed MCAP also
    lacks its summary and footer, everything the file holds up to its last complete record is
    written anew into a complete file that replaces it (same topics, types and QoS). The run's
    configuration, if the bag recorded one on ``configuration_topic``, goes back into
    ``custom_data``. A bag without ``/tf`` gets its scene (``scene.SceneWriter``) from its
    states. Returns the messages recovered and those written (the scene's among them), the
    counts its ``metadata.yaml`` declares.
    """
    bag = pathlib.Path(bag)
    rows = stream_records(bag)
    if not rows:
        raise BagDamaged(f"{bag}: no readable message to rebuild it from (left as it is)")
    with_scene = not any(row[0] == TF_TOPIC for row in rows)
    work = pathlib.Path(tempfile.mkdtemp(prefix=f".{bag.name}.reindex-", dir=bag.parent))
    rebuilt = work / bag.name  # the same name: the same file names inside metadata.yaml
    writer = BagWriter(rebuilt)
    scene = None
    try:
        for topic, msgtype, log_time, data, qos in rows:
            if topic not in writer.counts:
                writer.add_topic(topic, msgtype, qos)
            writer.write(topic, log_time, data)
            if topic == configuration_topic:
                text = typestore().deserialize_cdr(data, msgtype).data
                writer.set_custom_data(custom_data_key, text)
            kind = source_kind(topic) if with_scene else None
            if kind is not None:
                if scene is None:
                    values = _scene_values(writer, custom_data_key)
                    scene = SceneWriter.from_values(writer, values)
                scene.take(kind, log_time, typestore().deserialize_cdr(data, msgtype))
    finally:
        writer.close()
    written = sum(writer.counts.values())
    for old in bag.iterdir():
        old.unlink()
    for new in rebuilt.iterdir():
        os.replace(new, bag / new.name)
    shutil.rmtree(work)
    return Reindexed(len(rows), written)
