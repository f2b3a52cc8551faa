"""The live view: a real Foxglove WebSocket client subscribes to a running graph and decodes."""

from __future__ import annotations

import asyncio
import json
import os
import socket
import struct
import subprocess

from websockets.asyncio.client import connect

from slung_cli.testing import slung_command

SUBPROTOCOL = "foxglove.sdk.v1"  # foxglove-sdk 0.30: the successor of foxglove.websocket.v1
MESSAGE_DATA = 0x01  # binary opcode of the protocol's message data


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _first_message(
    port: int, topic: str, accept, timeout: float = 90.0
) -> tuple[dict, dict]:
    """Subscribe to ``topic``; return the channels and the first message ``accept`` takes.

    Connects as soon as the server is up (retrying until then).
    """
    deadline = asyncio.get_running_loop().time() + timeout
    while True:
        try:
            ws = await connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL])
            break
        except OSError:
            if asyncio.get_running_loop().time() > deadline:
                raise
            await asyncio.sleep(0.3)
    async with ws:
        channels: dict[str, dict] = {}
        while topic not in channels:
            frame = await asyncio.wait_for(ws.recv(), timeout)
            if isinstance(frame, str):
                op = json.loads(frame)
                if op["op"] == "advertise":
                    channels.update({c["topic"]: c for c in op["channels"]})
        channel = channels[topic]
        await ws.send(
            json.dumps(
                {"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channel["id"]}]}
            )
        )
        while True:
            frame = await asyncio.wait_for(ws.recv(), timeout)
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                subscription, _log_time = struct.unpack_from("<IQ", frame, 1)
                assert subscription == 7
                message = json.loads(frame[13:])
                if accept(message):
                    return channels, message


def _live_run(tmp_path, duration: float, accept, *extra: str) -> tuple[int, str, int, dict, dict]:
    """Fly thesis_step with ``--live``; return (port, output, exit code, channels, message).

    The message is the first ``/metrics`` one that ``accept`` takes, from a client that
    subscribes as soon as the server is up.
    """
    port = _free_port()
    cmd = slung_command(
        "run",
        "thesis_step",
        "--set",
        f"duration={duration:g}",
        "--live",
        *extra,
        "--live-port",
        str(port),
        "--no-figures",
        "--out",
        str(tmp_path / "run"),
    )
    run = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=os.environ)
    try:
        channels, message = asyncio.run(_first_message(port, "/metrics", accept))
    finally:
        out, _ = run.communicate(timeout=180)
    return port, out.decode(), run.returncode, channels, message


def test_a_websocket_client_subscribes_to_the_live_run_and_decodes_its_metrics(tmp_path):
    _, text, code, channels, metrics = _live_run(tmp_path, 12, lambda m: m["sim_time_s"] > 1.0)
    assert code == 0, text[-3000:]
    assert {"/tf", "/scene", "/points", "/metrics"} <= set(channels)
    assert channels["/tf"]["schemaName"] == "foxglove.FrameTransforms"
    assert channels["/metrics"]["encoding"] == "json"
    assert 1.0 < metrics["sim_time_s"] <= 12.0
    # the cable holds the payload: tension about its weight (0.175 kg)
    assert 0.5 < metrics["cable_tension_n"] < 5.0


def test_live_wait_holds_the_flight_until_a_viewer_subscribes(tmp_path):
    """A 3 s flight would be over before a viewer connects; with --live-wait it sees the start."""
    port, text, code, _, first = _live_run(tmp_path, 3, lambda m: True, "--live-wait")
    assert code == 0, text[-3000:]
    assert f"ws://127.0.0.1:{port}" in text  # the run says where to connect
    assert first["sim_time_s"] < 0.5  # the viewer saw the flight from its first steps
