#!/usr/bin/python3
"""The Python package's overhead against the command line on the paper's log (60 s at
1 kHz): `spinroll estimate LOG -o EST` against spinroll.estimate(LOG) (a path),
spinroll.estimate(columns) (a dict of arrays from read_log) and the Estimator fed row by
row. Best of N runs each; the command's time includes its process start and its CSV output.

    PYTHONPATH=build/python bench/python_overhead.py [BUILD/spinroll] [--repeats N]
"""

import argparse
import os
import pathlib
import subprocess
import tempfile
import time

import numpy as np

import spinroll

ROOT = pathlib.Path(__file__).resolve().parents[1]


def best(f, n):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spinroll", nargs="?", default=str(ROOT / "build" / "spinroll"))
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "paper.csv")
        est = os.path.join(tmp, "est.csv")
        subprocess.run([a.spinroll, "simulate", str(ROOT / "scenarios" / "paper-fig3-magnetometer.toml"), "-o", log],
                       check=True)
        columns = spinroll.read_log(log)
        n = len(columns["t"])
        cli = best(lambda: subprocess.run([a.spinroll, "estimate", log, "-o", est], check=True), a.repeats)
        path = best(lambda: spinroll.estimate(log), a.repeats)
        cols = best(lambda: spinroll.estimate(columns), a.repeats)
        read = best(lambda: spinroll.read_log(log), a.repeats)

        def steps():
            e = spinroll.Estimator()
            g, y, z = columns["gyro_x"], columns["mag_y"], columns["mag_z"]
            for i, t in enumerate(columns["t"]):
                e.gyro(t, g[i])
                e.magnetometer(t, y[i], z[i])
                e.flush()

        step = best(steps, max(1, a.repeats // 2))
        print("paper log, %d rows (best of %d)" % (n, a.repeats))
        print("  spinroll estimate LOG -o EST      %8.1f ms" % (1e3 * cli))
        print("  spinroll.estimate(path)           %8.1f ms  (%+.0f %% against the command)" %
              (1e3 * path, 100 * (path / cli - 1)))
        print("  spinroll.estimate(columns)        %8.1f ms  (%+.0f %%)" % (1e3 * cols, 100 * (cols / cli - 1)))
        print("  spinroll.read_log(path)           %8.1f ms" % (1e3 * read))
        print("  Estimator, sample by sample       %8.1f ms  (%.2f us a row)" % (1e3 * step, 1e6 * step / n))


if __name__ == "__main__":
    main()
