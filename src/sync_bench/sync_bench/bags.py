"""Benchmark of the bag tools, one run: recorder throughput without loss, bag size, replay timing.

    python -m sync_bench.bags [--burst N] [--steps K]

1. A burst of N SyncErrors published as fast as one reliable keep-all rclpy publisher can into
   the recorder: messages/s over the recorded span, and how many were lost.
2. The n = 6 lockstep ring, bench.py's scenario, at dt = 1 ms, a 1 kHz control loop, recorded by
   `launch --record`: steps/s, recorded messages/s, and the bag's bytes per minute of run time.
3. That bag replayed at rate 1 into a recorder: the replay's publish-time error p50 and p99.

Absolute numbers depend on the machine's load; the run prints the load average it saw.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
import yaml
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from sync_control.core.fields import Field
from sync_tools.bag.reader import bag_info, read_messages
from sync_tools.launch import stop_process
from sync_tools.options import add_option

from .bench import ring_scenario

MATCH_TIMEOUT_S = 30.0
TOPIC = "/bench_burst"
# The options that take a number.
BURST = Field("messages in the burst", "integer", "", 1000, 1_000_000, default=20000)
STEPS = Field("steps of the 1 kHz run", "integer", "", 100, 600_000, default=3000)


def _start_recorder(bag: Path, ready: Path, *topics: str) -> subprocess.Popen:
    recorder = subprocess.Popen(
        [sys.executable, "-m", "sync_tools.bag.recorder", "-o", str(bag), "--ready-file", str(ready), *topics],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + MATCH_TIMEOUT_S
    while not ready.exists():
        if recorder.poll() is not None or time.monotonic() > deadline:
            raise SystemExit("sync_bench.bags: the recorder did not start")
        time.sleep(0.02)
    return recorder


def burst(count: int, workdir: Path) -> dict:
    """Publish `count` messages as fast as possible into a recorder; rate and loss as recorded."""
    from sync_msgs.msg import SyncError

    bag = workdir / "burst"
    recorder = _start_recorder(bag, workdir / "burst.ready", TOPIC)
    rclpy.init()
    node = rclpy.create_node("bench_burst", enable_rosout=False, start_parameter_services=False)
    try:
        publisher = node.create_publisher(
            SyncError, TOPIC, QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
        )
        deadline = time.monotonic() + MATCH_TIMEOUT_S
        while publisher.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                raise SystemExit("sync_bench.bags: the recorder never subscribed")
            time.sleep(0.01)
        msg = SyncError(agent=1, e=[0.0], w=[0.0], w_dot=[0.0], eps=[0.0], z=[0.0])
        start = time.perf_counter()
        for step in range(count):
            msg.step = step
            publisher.publish(msg)
        published_s = time.perf_counter() - start
        publisher.wait_for_all_acked(Duration(seconds=60))
    finally:
        node.destroy_node()
        rclpy.shutdown()
    stop_process(recorder, signal.SIGINT)
    times = [t for _, _, t, _ in read_messages(bag, [TOPIC])]
    span = (times[-1] - times[0]) * 1e-9 if len(times) > 1 else float("nan")
    return {
        "published": count,
        "recorded": len(times),
        "publish_rate": count / published_s,
        "record_rate": len(times) / span,
    }


def ring_at_1khz(steps: int, workdir: Path) -> tuple[Path, dict]:
    """Record the n = 6 ring at 1 kHz for `steps` steps; the bag and its figures."""
    raw = ring_scenario(6, steps)
    raw["dt"] = 0.001
    raw["duration"] = steps * raw["dt"]
    scenario = workdir / "ring6_1khz.yaml"
    scenario.write_text(yaml.safe_dump(raw))
    bag = workdir / "ring6"
    started = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "sync_tools.launch", str(scenario), "--record", str(bag)], capture_output=True, text=True
    )
    wall = time.monotonic() - started
    found = re.search(r"\((\d+) steps/s\)", done.stderr + done.stdout)
    if done.returncode != 0 or not found:
        raise SystemExit(f"sync_bench.bags: graph run failed:\n{done.stderr[-2000:]}")
    info = bag_info(bag)
    rate = float(found.group(1))
    # Messages per step, as recorded: per agent its state, sync_error and command, its desired
    # states a block at a time, /clock (all of them every step at this 1 ms period but desired).
    per_step = info["message_count"] / steps
    return bag, {
        "steps": steps,
        "steps_per_s": rate,
        "messages": info["message_count"],
        "recorded_rate": per_step * rate,
        "bytes": info["size_bytes"],
        "bytes_per_minute": info["size_bytes"] / (steps * raw["dt"]) * 60.0,
        "wall_s": wall,
    }


def replay_timing(bag: Path, workdir: Path) -> dict:
    """Replay `bag` into a recorder; the replay's timing figures."""
    recorder = _start_recorder(workdir / "replayed", workdir / "replayed.ready")
    try:
        done = subprocess.run(
            [sys.executable, "-m", "sync_tools.bag.replay", str(bag), "--wait-for-subscribers", "1"],
            capture_output=True,
            text=True,
        )
    finally:
        stop_process(recorder, signal.SIGINT)
    found = re.search(r"replay: (\d+) messages .* p50 (\d+) us, p99 (\d+) us, max (\d+) us", done.stdout)
    if done.returncode != 0 or not found:
        raise SystemExit(f"sync_bench.bags: replay failed:\n{done.stderr[-2000:]}")
    count, p50, p99, worst = map(int, found.groups())
    return {
        "messages": count,
        "p50_us": p50,
        "p99_us": p99,
        "max_us": worst,
        "rerecorded": bag_info(workdir / "replayed")["message_count"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sync_bench.bags", description=__doc__.splitlines()[0])
    add_option(parser, BURST, "--burst", metavar="N")
    add_option(parser, STEPS, "--steps", metavar="K")
    args = parser.parse_args(argv)
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        b = burst(args.burst, workdir)
        bag, r = ring_at_1khz(args.steps, workdir)
        t = replay_timing(bag, workdir)
    print(f"load average at start: {load:.1f} ({os.cpu_count()} cores)")
    print(
        f"recorder burst: {b['recorded']}/{b['published']} recorded ({b['published'] - b['recorded']} lost), "
        f"published at {b['publish_rate']:.0f} msg/s, recorded at {b['record_rate']:.0f} msg/s"
    )
    print(
        f"6 agents at 1 kHz, lockstep, {r['steps']} steps: {r['steps_per_s']:.0f} steps/s "
        f"= {r['recorded_rate']:.0f} recorded msg/s, {r['messages']} messages, "
        f"bag {r['bytes'] / 1024:.0f} KiB = {r['bytes_per_minute'] / 2**20:.1f} MiB per minute of run time"
    )
    print(
        f"replay of that bag at rate 1 into a recorder: {t['messages']} messages "
        f"({t['rerecorded']} re-recorded), timing error p50 {t['p50_us']} us, p99 {t['p99_us']} us, "
        f"max {t['max_us']} us"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
