"""rosbag2 MCAP bags with rosbags: the type store, a crash-tolerant writer, a reader. ROS-free.

Standard types come from rosbags' ROS 2 Jazzy store; ``slung_msgs`` types are parsed from the
installed ``.msg`` files (the ament index's share directory), so the definitions embedded in a
bag are the real ones.
"""

from __future__ import annotations

from dataclasses import dataclass
import os
import pathlib
import struct
import sys
from typing import Any, Iterator
import zlib

from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

BAG_VERSION = 9
_TYPESTORE: Typestore | None = None


def slung_msgs_dir() -> pathlib.Path:
    """share/slung_msgs/msg of the installed interfaces (found through the ament index)."""
    from ament_index_python.packages import get_package_share_directory

    return pathlib.Path(get_package_share_directory("slung_msgs")) / "msg"


def typestore() -> Typestore:
    """Jazzy's standard types plus every ``slung_msgs/msg/*.msg``."""
    global _TYPESTORE
    if _TYPESTORE is None:
        store = get_typestore(Stores.ROS2_JAZZY)
        types: dict = {}
        for path in sorted(slung_msgs_dir().glob("*.msg")):
            types.update(get_types_from_msg(path.read_text(), f"slung_msgs/msg/{path.stem}"))
        store.register(types)
        _TYPESTORE = store
    return _TYPESTORE


@dataclass(frozen=True)
class QosSpec:
    """The QoS a topic is offered with (reliability, durability, depth), for the bag's metadata."""

    reliable: bool = True
    transient_local: bool = False
    depth: int = 10

    def to_rosbags(self) -> Qos:
        """As rosbags' ``Qos``."""
        never = QosTime(sec=2147483647, nsec=4294967295)
        return Qos(
            QosHistory.KEEP_LAST,
            self.depth,
            QosReliability.RELIABLE if self.reliable else QosReliability.BEST_EFFORT,
            QosDurability.TRANSIENT_LOCAL if self.transient_local else QosDurability.VOLATILE,
            never,
            never,
            QosLiveliness.AUTOMATIC,
            never,
            False,
        )


class BagWriter:
    """rosbag2 (metadata version 9) MCAP writer that survives being killed.

    Every completed chunk (~1 MiB) is flushed to the file at once, so a recorder killed with
    SIGKILL leaves an MCAP file readable up to its last chunk; ``close()`` writes the summary
    and ``metadata.yaml``.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = pathlib.Path(path)
        self._writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        _checksum_chunks(self._writer.storage)
        self._connections: dict[str, Any] = {}
        self._chunks_flushed = 0
        self.counts: dict[str, int] = {}
        self.custom_data: dict[str, str] = {}

    def add_topic(self, topic: str, msgtype: str, qos: QosSpec = QosSpec()) -> None:  # noqa: B008
        """Register ``topic`` of ``msgtype`` (``pkg/msg/Type``)."""
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=typestore(), offered_qos_profiles=[qos.to_rosbags()]
        )
        self.counts[topic] = 0

    def write(self, topic: str, stamp_ns: int, cdr: bytes) -> None:
        """Append one serialized message received at ``stamp_ns``."""
        self._writer.write(self._connections[topic], stamp_ns, cdr)
        self.counts[topic] += 1
        storage = self._writer.storage
        chunks = len(getattr(storage, "chunks", ()))
        if chunks != self._chunks_flushed:
            storage.bio.flush()
            self._chunks_flushed = chunks

    def set_custom_data(self, key: str, value: str) -> None:
        """Store ``key: value`` in the ``custom_data`` of metadata.yaml (written at close)."""
        self._writer.set_custom_data(key, value)
        self.custom_data[key] = value

    def close(self) -> None:
        """Finish the file: summary, footer and metadata.yaml (once, even if that fails)."""
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.close()


#: Where a chunk record keeps its CRC: opcode (1), record length (8), message start and end time
#: and uncompressed size (3 × 8), then ``uncompressed_crc`` (uint32, MCAP specification).
_CHUNK_CRC_OFFSET = 1 + 8 + 3 * 8


def _checksum_chunks(storage) -> None:
    """Make rosbags' MCAP writer fill in each chunk's CRC (it writes 0: "not computed").

    With the CRC, a reader (rosbags', mcap's with ``validate_crcs``) tells bytes overwritten in
    a chunk from the recording instead of reading them back as data. The CRC32 of the chunk's
    uncompressed records is written into its record once rosbags has written it.
    """
    close_chunk = storage.close_chunk

    def close_and_checksum() -> None:
        records = storage.chunk.bio.getvalue()
        start = storage.bio.tell()
        close_chunk()
        end = storage.bio.tell()
        storage.bio.seek(start + _CHUNK_CRC_OFFSET)
        storage.bio.write(struct.pack("<I", zlib.crc32(records)))
        storage.bio.seek(end)

    storage.close_chunk = close_and_checksum


@dataclass
class BagMessage:
    """One decoded message of a bag."""

    topic: str
    msgtype: str
    log_time_ns: int
    msg: Any


def read_bag(path: str | os.PathLike, topics: list[str] | None = None) -> Iterator[BagMessage]:
    """Yield the decoded messages of a rosbag2 bag in log-time order (optionally ``topics``).

    A damaged bag is read as far as it can be (``read_raw``).
    """
    store = typestore()
    for topic, msgtype, timestamp, raw in read_raw(pathlib.Path(path), topics):
        yield BagMessage(topic, msgtype, timestamp, store.deserialize_cdr(raw, msgtype))


def annotate_bag(bag: pathlib.Path, data: dict) -> None:
    """Add ``data`` to the bag's metadata.yaml ``custom_data`` (scenario, controller, ...)."""
    import yaml

    path = pathlib.Path(bag) / "metadata.yaml"
    meta = yaml.safe_load(path.read_text())
    info = meta["rosbag2_bagfile_information"]
    custom = dict(info.get("custom_data") or {})
    custom.update({k: str(v) for k, v in data.items()})
    info["custom_data"] = custom
    path.write_text(yaml.safe_dump(meta, sort_keys=False))


def bag_claims(bag: pathlib.Path) -> int | None:
    """Return how many messages the bag's metadata or MCAP summary lists (None: neither)."""
    from rosbags.rosbag2 import Reader

    try:
        with Reader(pathlib.Path(bag)) as reader:
            return int(reader.message_count)
    except Exception:  # noqa: BLE001 - no readable index: nothing is claimed
        return None


def bag_topics(bag: str | os.PathLike) -> dict[str, str]:
    """Return ``{topic: type}`` of a bag (from its MCAP channels if metadata.yaml is damaged)."""
    from rosbags.rosbag2 import Reader

    try:
        with Reader(pathlib.Path(bag)) as reader:
            return {c.topic: c.msgtype for c in reader.connections}
    except Exception:  # noqa: BLE001 - a damaged bag: the stream still names its channels
        return {topic: msgtype for topic, msgtype, _, _ in _stream_mcap(pathlib.Path(bag))}


class BagDamaged(ValueError):
    """A bag holds no readable message; the message names the bag and the damage."""


class NoSuchBag(ValueError):
    """Nothing a bag could be read from is where the user pointed: "no such bag: PATH"."""


def find_bag(path: str | pathlib.Path) -> pathlib.Path:
    """Return the bag at ``path``: a bag directory, a run's folder (its ``bag/``) or an .mcap file.

    Raises ``NoSuchBag`` when nothing is there, or a directory holds neither an .mcap file nor a
    ``bag/`` that does. A bag that is there but damaged is ``read_raw``'s business.
    """
    path = pathlib.Path(path)
    if path.is_file():
        return path
    if not path.is_dir():
        raise NoSuchBag(f"no such bag: {path}")
    if any(path.glob("*.mcap")):
        return path
    if (path / "bag").is_dir() and any((path / "bag").glob("*.mcap")):
        return path / "bag"
    raise NoSuchBag(f"no such bag: {path} (a directory with no .mcap file, nor a run's bag/)")


def read_raw(bag: pathlib.Path, topics: list[str] | None = None):
    """(topic, msgtype, log_time_ns, raw CDR) of every readable message, in log-time order.

    A damaged bag — no metadata.yaml, an MCAP file cut short or overwritten — is read as far as
    its MCAP stream holds, and stderr says so and how much was recovered; a bag with nothing
    readable raises ``BagDamaged``. ``topics``: only these (None: all).
    """
    from mcap.reader import make_reader

    bag = pathlib.Path(bag)
    wanted = None if topics is None else set(topics)
    files = sorted(bag.glob("*.mcap")) if bag.is_dir() else [bag]
    if not files:
        raise BagDamaged(f"{bag}: no .mcap file")
    given = 0
    try:
        with open(files[0], "rb") as f:  # the chunks' CRCs checked: overwritten bytes show
            reader = make_reader(f, validate_crcs=True)
            for schema, channel, message in reader.iter_messages(topics=wanted):
                yield channel.topic, schema.name if schema else "", message.log_time, message.data
                given += 1
        return
    except Exception as exc:  # noqa: BLE001 - a damaged bag: fall back to streaming its MCAP file
        print(f"damaged bag {bag} ({exc}); reading what its MCAP stream holds", file=sys.stderr)
    rows = [row for row in _stream_mcap(bag) if wanted is None or row[0] in wanted]
    if not rows and not given:
        raise BagDamaged(f"damaged bag {bag}: no readable message (its MCAP file is empty or cut)")
    yield from rows[given:]  # the stream is in log-time order too: skip what was given


def _stream_mcap(bag: pathlib.Path):
    """Yield the messages of the MCAP file read front to back, up to the first damaged record.

    Rows are (topic, msgtype, log_time_ns, raw CDR), in log-time order.
    """
    for topic, msgtype, log_time, data, _ in stream_records(bag):
        yield topic, msgtype, log_time, data


def stream_records(bag: pathlib.Path) -> list[tuple[str, str, int, bytes, QosSpec]]:
    """Return what an MCAP file holds up to its first damaged record, sorted by log time.

    Rows are (topic, msgtype, log_time_ns, raw CDR, the QoS its channel was offered with).
    """
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    files = sorted(bag.glob("*.mcap")) if bag.is_dir() else [bag]
    if not files:
        raise BagDamaged(f"{bag}: no .mcap file")
    rows, schemas, channels = [], {}, {}
    with open(files[0], "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    qos = _qos_of(record.metadata.get("offered_qos_profiles", ""))
                    channels[record.id] = (record.topic, record.schema_id, qos)
                elif isinstance(record, Message) and record.channel_id in channels:
                    topic, schema_id, qos = channels[record.channel_id]
                    rows.append(
                        (
                            topic,
                            schemas.get(schema_id, ""),
                            record.log_time,
                            bytes(record.data),
                            qos,
                        )
                    )
        except Exception as exc:  # noqa: BLE001 - truncated: keep what came before the damage
            print(
                f"{bag}: the MCAP stream ends early ({type(exc).__name__}: {exc}); "
                f"{len(rows)} messages recovered, the rest is lost",
                file=sys.stderr,
            )
    rows.sort(key=lambda r: r[2])
    return rows


def _qos_of(profiles_yaml: str) -> QosSpec:
    """Return the QosSpec of a rosbag2 ``offered_qos_profiles`` YAML text (default if empty)."""
    import yaml

    profiles = yaml.safe_load(profiles_yaml) if profiles_yaml else None
    if not profiles:
        return QosSpec()
    first = profiles[0]
    return QosSpec(
        reliable=str(first.get("reliability", "reliable")) == "reliable",
        transient_local=str(first.get("durability", "volatile")) == "transient_local",
        depth=int(first.get("depth", 10)),
    )
