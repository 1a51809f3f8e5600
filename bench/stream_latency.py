#!/usr/bin/python3
"""Latency of `spinroll estimate - -o - --stream`: the time from writing a log row into
the pipe to reading its estimate row back, for rows written at a steady pace.

    bench/stream_latency.py [BUILD/spinroll] [--rows N] [--rate-hz R] [--log LOG.csv]

Prints the percentiles (50, 90, 99, 99.9 %, max) in milliseconds. The log is the paper's
magnetometer scenario by default (simulated first into a temporary directory).
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spinroll", nargs="?", default=str(ROOT / "build" / "spinroll"))
    ap.add_argument("--rows", type=int, default=5000)
    ap.add_argument("--rate-hz", type=float, default=500.0, help="rows written per second")
    ap.add_argument("--log", help="sensor log to replay (default: the paper's scenario)")
    a = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        log = a.log
        if log is None:
            log = os.path.join(tmp, "paper.csv")
            subprocess.run([a.spinroll, "simulate", str(ROOT / "scenarios" / "paper-fig3-magnetometer.toml"),
                            "-o", log], check=True)
        lines = [l for l in pathlib.Path(log).read_text().splitlines(keepends=True)
                 if l.strip() and not l.startswith("#")]
        header, rows = lines[0], lines[1:1 + a.rows]
        p = subprocess.Popen([a.spinroll, "estimate", "-", "-o", "-", "--stream"], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, bufsize=0)
        sent = [0.0] * len(rows)
        received = []

        def reader():
            buf = b""
            fd = p.stdout.fileno()
            header_seen = False
            while True:
                chunk = os.read(fd, 65536)
                if not chunk:
                    return
                now = time.perf_counter()
                buf += chunk
                *done, buf = buf.split(b"\n")
                for _ in done:
                    if not header_seen:
                        header_seen = True
                        continue
                    received.append(now)

        t = threading.Thread(target=reader)
        t.start()
        p.stdin.write(header.encode())
        period = 1.0 / a.rate_hz
        start = time.perf_counter()
        for i, row in enumerate(rows):
            target = start + i * period
            while time.perf_counter() < target:
                time.sleep(max(0.0, min(period, target - time.perf_counter())))
            sent[i] = time.perf_counter()
            p.stdin.write(row.encode())
        p.stdin.close()
        t.join()
        p.wait()
        gyro_rows = [i for i, r in enumerate(rows) if r.split(",")[1] != ""]
        if len(received) != len(gyro_rows):
            sys.exit("bench/stream_latency.py: %d estimate rows for %d gyro rows" % (len(received), len(gyro_rows)))
        lat = sorted(1e3 * (r - sent[i]) for r, i in zip(received, gyro_rows))

        def pct(q):
            return lat[min(len(lat) - 1, int(q / 100.0 * len(lat)))]

        print("stream latency over %d rows at %g rows/s: p50 %.3f ms, p90 %.3f ms, p99 %.3f ms, "
              "p99.9 %.3f ms, max %.3f ms" % (len(lat), a.rate_hz, pct(50), pct(90), pct(99), pct(99.9), lat[-1]))


if __name__ == "__main__":
    main()
