"""A straightforward numpy implementation of one goalfilter tick, as the baseline that
`goalfilter bench tick` is compared with (issue 2): smoothing over a 1 s window, the straight-line
assistive action for every goal, cosine alignment, w ∝ w·exp(β·dt·(cos+1)), floor, cap at 0.95,
MAP, the paper's arbitration and the blend. Plans are left out (the Rust tick tracks them too), so
this baseline does less work than the tick it is compared with.

Run: python3 bench/numpy_reference.py [particles] [ticks]   (prints one JSON object)
Needs numpy; nothing in the project's build or tests uses this file.
"""

import json
import sys
import time

import numpy as np


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 32
    ticks = int(sys.argv[2]) if len(sys.argv) > 2 else 20000
    dt = 0.001
    window = 1000  # 1 s at 1 kHz
    angles = 2 * np.pi * np.arange(n) / n
    objects = np.stack([0.5 + 0.4 * np.cos(angles), 0.4 * np.sin(angles), np.full(n, 0.05)], axis=1)
    weights = np.full(n, 1.0 / n)
    ring = np.zeros((window, 3))
    ee = np.array([0.5, 0.0, 0.4])
    beta, cap, floor, gain, vmax = 10.0, 0.95, 1e-9, 2.0, 0.15
    samples = np.empty(ticks, dtype=np.int64)
    for k in range(ticks):
        w = k * 0.01
        toward = objects[0] - ee
        toward /= np.linalg.norm(toward)
        a_h = 0.1 * (toward + 0.3 * np.array([np.sin(w), np.cos(w), 0.0]))
        start = time.perf_counter_ns()
        # --- the tick ---
        ring[k % window] = a_h
        smoothed = ring[: min(k + 1, window)].mean(axis=0)
        a_r = gain * (objects - ee)
        norms = np.linalg.norm(a_r, axis=1, keepdims=True)
        a_r = np.where(norms > vmax, a_r * (vmax / np.maximum(norms, 1e-300)), a_r)
        cos = (a_r @ smoothed) / (np.linalg.norm(a_r, axis=1) * np.linalg.norm(smoothed) + 1e-300)
        weights = weights * np.exp(beta * dt * (cos + 1.0))
        weights /= weights.sum()
        weights = np.maximum(weights, floor)
        weights /= weights.sum()
        m = int(np.argmax(weights))
        if weights[m] > cap:
            others = weights.sum() - weights[m]
            weights *= (1.0 - cap) / others
            weights[m] = cap
        alpha = 0.1 if (weights[m] > 0.8 and (cos >= 0).any()) else 0.0
        command = alpha * a_r[m] + (1.0 - alpha) * a_h
        # ---
        samples[k] = time.perf_counter_ns() - start
        ee = ee + command * dt
    samples.sort()
    print(json.dumps({
        "bench": "tick-numpy",
        "particles": n,
        "ticks": ticks,
        "numpy": np.__version__,
        "p50_ns": int(samples[len(samples) // 2]),
        "p99_ns": int(samples[int(len(samples) * 0.99)]),
    }))


if __name__ == "__main__":
    main()
