#!/usr/bin/python3
"""The worked example of docs/python.md: the paper's magnetometer experiment simulated,
estimated, scored and drawn (docs/python-example.png). From the repository root, after
`make build`:  PYTHONPATH=build/python python3 docs/python_example.py [FIGURE.png]"""
import sys

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import spinroll

# 1. Simulate the scenario: 60 s at 1 kHz, gyro bias 0.01 rad/s, scale-factor error -0.05.
log = spinroll.simulate("scenarios/paper-fig3-magnetometer.toml")
print(len(log["t"]), "rows:", ", ".join(log))

# 2. Estimate the roll, and the gyro alone for comparison.
est = spinroll.estimate(log)
raw = spinroll.estimate(log, baseline="gyro")

# 3. Score both against the simulation's truth (the keys of `evaluate --json`).
for name, e in (("filter", est), ("gyro only", raw)):
    s = spinroll.evaluate(e, log)
    print(f"{name:10s} rms {s['rms_deg']:.4f} deg, max {s['max_deg']:.4f} deg, "
          f"offset {s['offset_deg']:+.4f} deg, NEES {s.get('roll_nees_mean', float('nan')):.2f}")

# 4. The roll error with its 3-sigma band, and the gyro errors against the truth.
t = est["t"]
err = np.degrees(np.angle(np.exp(1j * (est["roll"] - log["roll_true"][~np.isnan(log["gyro_x"])]))))
band = np.degrees(3 * est["roll_sigma"])
fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
ax[0].fill_between(t, -band, band, color="0.85", label="3 sigma")
ax[0].plot(t, err, lw=0.6, label="roll error")
ax[0].set_ylim(-0.5, 0.5); ax[0].set_ylabel("deg"); ax[0].legend(loc="upper right")
ax[1].plot(t, est["gyro_bias"], label="bias estimate")
ax[1].plot(t, log["gyro_bias_true"][~np.isnan(log["gyro_x"])], "k--", label="true")
ax[1].fill_between(t, est["gyro_bias"] - 3 * est["gyro_bias_sigma"],
                   est["gyro_bias"] + 3 * est["gyro_bias_sigma"], color="C0", alpha=0.2)
ax[1].set_ylim(-0.02, 0.04); ax[1].set_ylabel("rad/s"); ax[1].legend(loc="upper right")
ax[2].plot(t, est["gyro_scale_error"], label="scale-factor error estimate")
ax[2].plot(t, log["gyro_scale_error_true"][~np.isnan(log["gyro_x"])], "k--", label="true")
ax[2].set_ylim(-0.08, 0.02); ax[2].set_xlabel("t [s]"); ax[2].legend(loc="upper right")
fig.tight_layout()
fig.savefig(sys.argv[1] if len(sys.argv) > 1 else "paper-fig3.png", dpi=100)
