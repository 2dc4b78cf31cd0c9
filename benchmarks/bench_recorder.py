#!/usr/bin/env python3
"""Recorder throughput at the bridge's full output rate. Not a test.

    source ros_ws/env.sh && python benchmarks/bench_recorder.py [--seconds 5]
        [--executors single,events] [--sources synthetic,bridge]
        [--variants default,best_effort,clock_5ms,no_zstd,no_tf] [--rounds 2]

For each source x executor: a recorder process (``nao_sim_bridge.recorder_node
-a``) records while the source publishes:

* ``synthetic``: tests/fixtures/bag_publisher.py publishing message objects on
  the six 0.5 ms streams (/clock, /joint_states, /sensors/imu,
  /sensors/fsr/{left,right,cells}) at 2 kHz each with the contract QoS; drops =
  the publisher's own count - the bag's count.
* ``bridge``: the bridge node (realtime mode, x1) for ``--seconds`` of sim
  time; drops = stamps missing from the regular 0.5 ms sequence of each fast
  stream between its first and last recorded stamp.

Prints messages/s and MB/s sustained (bag span = first to last log time; MB
= serialized bytes, and bytes on disk after zstd), drops, and CPU per process
(user + system seconds / wall seconds over the recording window, 100 % = one
core), the recorder's CPU time per message recorded (us/msg: its CPU seconds over
the window / messages recorded), plus the writer queue peak of the recorder.
The machine is shared: the load average is printed with the table.

``--variants`` (bridge source only) runs the same bridge + recorder with one setting changed,
alternating the variants over ``--rounds`` rounds (a same-run A/B): ``best_effort`` (bridge
``fast_streams_reliable:=false``; the recorder adapts its subscription to the offer),
``clock_5ms`` (bridge ``clock_every_step:=false``), ``no_zstd`` (recorder ``compression: none``),
``no_tf`` (recorder ``derive_tf: false``). ``us/msg src`` is then the bridge's CPU per message
recorded, and ``src CPU/sim s`` its CPU seconds per sim second. Drops of ``clock_5ms`` count /clock against its 5 ms sequence.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import signal
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from fixtures.bag_msgs import FAST_STREAMS  # noqa: E402
from nao_sim_bridge.bag import BagReader  # noqa: E402
from nao_sim_bridge.contract import PHYSICS_DT_S  # noqa: E402


def cpu_seconds(pid: int) -> float:
    """utime + stime of a live process from /proc (0 if it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _stamp(data: bytes) -> int:
    sec, nsec = struct.unpack_from("<iI", data, 4)
    return sec * 10**9 + nsec


def wait_idle(bag: Path, quiet_s: float = 1.5, timeout_s: float = 120.0):
    deadline = time.monotonic() + timeout_s
    files = []
    while not files and time.monotonic() < deadline:
        files = list(bag.glob("*.mcap"))
        time.sleep(0.05)
    last, since = -1, time.monotonic()
    while time.monotonic() < deadline:
        size = files[0].stat().st_size
        if size != last:
            last, since = size, time.monotonic()
        elif time.monotonic() - since >= quiet_s:
            return
        time.sleep(0.1)


#: variant -> (bridge parameters, recorder config overrides)
VARIANTS = {"default": ([], {}),
            "best_effort": (["-p", "fast_streams_reliable:=false"], {}),
            "clock_5ms": (["-p", "clock_every_step:=false"], {}),
            "no_zstd": ([], {"compression": "none"}),
            "no_tf": ([], {"derive_tf": False})}


def run_one(source: str, executor: str, seconds: float, domain: int, workdir: Path,
            variant: str = "default") -> dict:
    import yaml
    from nao_sim_bridge.recorder_node import load_config
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    bag = workdir / f"{source}_{executor}_{variant}_{len(list(workdir.iterdir()))}"
    bridge_args, rec_cfg = VARIANTS[variant]
    cfg_path = workdir / f"recorder_{variant}_{len(list(workdir.iterdir()))}.yaml"
    cfg_path.write_text(yaml.safe_dump({"recorder": dict(load_config(), **rec_cfg)}))
    rec = subprocess.Popen([sys.executable, "-m", "nao_sim_bridge.recorder_node", "-a", "-o",
                            str(bag), "--executor", executor, "--config", str(cfg_path)], env=env, text=True,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    time.sleep(1.0)
    if source == "synthetic":
        src = subprocess.Popen([sys.executable, str(ROOT / "tests/fixtures/bag_publisher.py"),
                                "--topics", ",".join(FAST_STREAMS), "--rate-hz",
                                str(1.0 / PHYSICS_DT_S), "--duration-s", str(seconds),
                                "--count", "2000", "--objects"], env=env, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    else:
        src = subprocess.Popen([sys.executable, "-m", "nao_sim_bridge.bridge_node", "--ros-args",
                                "-p", "mode:=realtime", "-p", f"duration_s:={seconds}", *bridge_args,
                                # start once the recorder listens, so every variant's bag spans the run
                                "-p", "start_when_subscribed:=" + ",".join(FAST_STREAMS)],
                               env=env, text=True, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT)
    t0 = time.monotonic()
    load0 = os.getloadavg()[0]
    c_rec0, c_src0 = cpu_seconds(rec.pid), cpu_seconds(src.pid)
    c_src1 = c_src0
    while src.poll() is None:
        c_src1 = cpu_seconds(src.pid) or c_src1
        time.sleep(0.2)
        if time.monotonic() - t0 > 20 * seconds + 60:
            src.send_signal(signal.SIGINT)
    t_src = time.monotonic() - t0
    src_out = src.communicate()[0]
    wait_idle(bag)
    t_rec = time.monotonic() - t0
    c_rec1 = cpu_seconds(rec.pid)
    rec.send_signal(signal.SIGINT)
    rec_out = rec.communicate(timeout=60)[0]
    r = BagReader(bag, partial_ok=True)
    msgs = list(r.messages())
    span_s = max(1e-9, (r.end_ns - r.start_ns) * 1e-9)
    nbytes = sum(len(m.data) for m in msgs)
    disk = sum(p.stat().st_size for p in bag.iterdir())
    counts = {t: i.count for t, i in r.topics.items()}
    if source == "synthetic":
        lines = [ln for ln in src_out.splitlines() if ln.startswith("{")]
        published = json.loads(lines[-1])["published"] if lines else {}
        drops = sum(published.values()) - sum(counts.get(t, 0) for t in published)
        sent = sum(published.values())
    else:
        drops, sent = 0, 0
        step = int(round(PHYSICS_DT_S * 1e9))
        for t in FAST_STREAMS:
            stamps = sorted({_stamp(m.data) for m in msgs if m.topic == t})
            every = 10 if t == "/clock" and variant == "clock_5ms" else 1
            if len(stamps) > 1:
                expected = (stamps[-1] - stamps[0]) // (step * every) + 1
                drops += expected - len(stamps)
                sent += expected
    peak = re.search(r"writer queue peak (\d+)", rec_out)
    fast = sum(counts.get(t, 0) for t in FAST_STREAMS)
    return {
        "source": source, "executor": executor, "variant": variant, "msgs": len(msgs), "fast": fast,
        "span_s": span_s, "msg_per_s": len(msgs) / span_s, "MB_per_s": nbytes / span_s / 1e6,
        "disk_MB_per_s": disk / span_s / 1e6, "sent": sent, "drops": drops,
        "cpu_rec": (c_rec1 - c_rec0) / t_rec, "cpu_src": (c_src1 - c_src0) / t_src,
        "queue_peak": int(peak.group(1)) if peak else -1, "complete": r.complete,
        "load_avg_1min": load0, "publish_s": t_src,
        "cpu_us_per_msg": 1e6 * (c_rec1 - c_rec0) / max(1, len(msgs)),
        "src_us_per_msg": 1e6 * (c_src1 - c_src0) / max(1, len(msgs)),
        # the bridge's CPU per sim second: it publishes the whole run whatever the recorder got
        "src_cpu_per_sim_s": (c_src1 - c_src0) / seconds if source == "bridge" else float("nan"),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="publishing time per run [s]")
    ap.add_argument("--executors", default="single,events")
    ap.add_argument("--sources", default="synthetic,bridge")
    ap.add_argument("--domain", type=int, default=150, help="first ROS_DOMAIN_ID used")
    ap.add_argument("--variants", default="", help="comma-separated, bridge source only: "
                    + ",".join(VARIANTS) + " (best_effort: bridge fast_streams_reliable:=false; clock_5ms: "
                    "clock_every_step:=false; no_zstd / no_tf: recorder compression none / derive_tf "
                    "false), alternated over --rounds; '' = the source x executor table")
    ap.add_argument("--rounds", type=int, default=1, help="--variants: alternate them this many times")
    a = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_recorder_") as tmp:
        k = 0
        for variant in [v for _ in range(a.rounds) for v in a.variants.split(",") if v]:
            if variant not in VARIANTS:
                ap.error(f"unknown variant {variant!r}; choose from {', '.join(VARIANTS)}")
            # one domain for every variant run (they run one after another)
            rows.append(run_one("bridge", a.executors.split(",")[-1], a.seconds, a.domain,
                                Path(tmp), variant))
            k += 1
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
        for source in ([] if a.variants else a.sources.split(",")):
            for executor in a.executors.split(","):
                rows.append(run_one(source, executor, a.seconds, a.domain + k, Path(tmp)))
                k += 1
                print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    head = (f"{'source':<10} {'executor':<8} {'variant':<11} {'msgs':>7} {'msg/s':>8} {'MB/s':>6} "
            f"{'disk MB/s':>9} {'drops':>11} {'CPU rec':>8} {'us/msg':>6} {'CPU src':>8} {'queue':>6}")
    load = os.getloadavg()
    print(f"# {os.cpu_count()} CPU cores, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; "
          f"{a.seconds:g} s per run; CPU 100 % = one core")
    print(head)
    print("-" * len(head))
    for r in rows:
        drops = f"{r['drops']}/{r['sent']}"
        print(f"{r['source']:<10} {r['executor']:<8} {r['variant']:<11} {r['msgs']:>7} {r['msg_per_s']:>8.0f} "
              f"{r['MB_per_s']:>6.2f} {r['disk_MB_per_s']:>9.2f} {drops:>11} "
              f"{100 * r['cpu_rec']:>7.0f}% {r['cpu_us_per_msg']:>6.0f} "
              f"{100 * r['cpu_src']:>7.0f}% {r['src_us_per_msg']:>10.1f} {r['src_cpu_per_sim_s']:>13.2f} {r['queue_peak']:>6}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
