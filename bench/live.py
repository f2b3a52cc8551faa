#!/usr/bin/env python3
"""Benchmark (not a test): what the live view costs a run, with a Foxglove client watching.

Runs `./slung run thesis_step --no-animation` alternately without `--live` and with `--live`
and a WebSocket client (websockets, protocol foxglove.sdk.v1) subscribed to every channel and
reading everything it is sent; prints each wall time and the ratio of the medians.

Usage: python bench/live.py [pairs]   (from the repository root; `make build` first)
"""

from __future__ import annotations

import asyncio
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import threading

from websockets.asyncio.client import connect

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAIRS = int(sys.argv[1]) if len(sys.argv) > 1 else 3
PORT = 8791


async def watch(stop: threading.Event) -> int:
    """Subscribe to every advertised channel and read until ``stop``; return messages read."""
    while not stop.is_set():
        try:
            ws = await connect(f"ws://127.0.0.1:{PORT}", subprotocols=["foxglove.sdk.v1"])
            break
        except OSError:
            await asyncio.sleep(0.2)
    else:
        return 0
    count, next_id = 0, 1
    async with ws:
        while not stop.is_set():
            try:
                frame = await asyncio.wait_for(ws.recv(), 0.5)
            except (TimeoutError, asyncio.TimeoutError):
                continue
            except Exception:  # noqa: BLE001 - the run ended and closed the server
                break
            if isinstance(frame, str) and json.loads(frame)["op"] == "advertise":
                subs = []
                for channel in json.loads(frame)["channels"]:
                    subs.append({"id": next_id, "channelId": channel["id"]})
                    next_id += 1
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            elif isinstance(frame, bytes):
                count += 1
    return count


def run(live: bool) -> tuple[float, int]:
    out = pathlib.Path(tempfile.mkdtemp(prefix="bench-live-"))
    cmd = [str(ROOT / "slung"), "run", "thesis_step", "--no-animation", "--out", str(out)]
    if live:
        cmd += ["--live", "--live-port", str(PORT)]
    stop = threading.Event()
    result = {}
    client = threading.Thread(target=lambda: result.update(n=asyncio.run(watch(stop))))
    if live:
        client.start()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    stop.set()
    if live:
        client.join()
    wall = json.loads((out / "summary.json").read_text())["wall_time_s"]
    return wall, result.get("n", 0)


def main() -> int:
    without, with_view = [], []
    for _ in range(PAIRS):
        wall, _ = run(False)
        without.append(wall)
        wall, received = run(True)
        with_view.append(wall)
        print(f"without {without[-1]:.1f} s | live + client {wall:.1f} s ({received} messages)")
    a, b = statistics.median(without), statistics.median(with_view)
    print(f"median without {a:.1f} s, with {b:.1f} s: {b / a:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
