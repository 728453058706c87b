"""The tick `goalfilter bench tick --no-plans` times, written in numpy: the baseline it is compared with
(issues 2 and 20).

It does the same work as the Rust tick with the default configuration on the same synthetic workload
(`goalfilter_core::workload`): N goals on a circle, a simulated human driving toward goal 0 with a
wobble, pausing and pulling up. Each tick: the input's mean over a 1 s window (a running sum, O(1), as
the Rust window keeps); the straight-line assistive action for every goal (gain 4 /s, at most
0.15 m/s); its exponential average (time constant 0.5 s); the cosine of the smoothed input with the
action (from the way to the goal: the speed limit leaves the direction) and with its average; the
no-match gate; the update w ∝ w·exp(β·dt·(cos − 1)) with β = 5 /s, the open world's share outside the
set, the floor 1e-9 and the cap 0.95; goal switching at 0.1 /s; the rest evidence while the human is
idle (10 /s within 3 cm); the MAP goal held within a margin of 2; the paper's arbitration (α = 0.1
above 0.8) and the blend. What the Rust tick checks that this workload cannot trigger (feasibility,
NaN inputs) is left out.

It prints the final weights too, so `goalfilter bench tick` can check that the two computed the same
belief (to rounding: the window's sum is kept in another order).

Run: python3 bench/numpy_reference.py [particles] [ticks] [warmup]   (prints one JSON object), or
`python3 bench/numpy_reference.py serve PARTICLES WARMUP`, which runs blocks of ticks on request (`run K S`
on stdin runs S seconds of untimed ticks, then prints K ticks' times; `weights` prints the belief), so that `goalfilter bench tick` can interleave them
with its own and both meet the same state of a shared machine.
Needs numpy; nothing in the project's build or tests needs this file.
"""

import json
import math
import sys
import time

import numpy as np

DT_S = 0.001
WINDOW = 1000  # 1 s at 1 kHz
CYCLE_TICKS = 4000
START_M = (0.5, 0.0, 0.4)
GAIN_PER_S, MAX_SPEED = 4.0, 0.15
BETA_PER_S, FLOOR, CAP = 5.0, 1e-9, 0.95
SWITCH_RATE_PER_S = 0.1
REST_PER_S, REST_RADIUS_M = 10.0, 0.03
MAP_MARGIN = 2.0
ALPHA, CONFIDENCE = 0.1, 0.8
IDLE_M_PER_S = 1e-3
MIN_NORM = 1e-12


def workload_input(k: int, ee: np.ndarray, goal0: np.ndarray) -> np.ndarray:
    """The simulated human's input at tick k (`Workload::input`): not timed."""
    phase = k % CYCLE_TICKS
    if phase >= 3400:
        return np.array([0.0, 0.0, 0.1])
    if phase >= 3000:
        return np.zeros(3)
    toward = goal0 - ee
    norm = math.sqrt(toward @ toward)
    toward = toward / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])
    wobble = k * 0.01
    return (toward + np.array([math.sin(wobble), math.cos(wobble), 0.0]) * 0.3) * 0.1


def reweigh(w, outside, factors, neutral):
    """w·factors, the floor, the cap: `Belief::update`'s arithmetic. Returns w, outside, the MAP index."""
    w = w * factors
    outside *= neutral
    total = w.sum() + outside
    w /= total
    outside /= total
    if (w < FLOOR).any():
        w = np.maximum(w, FLOOR)
        total = w.sum() + outside
        w /= total
        outside /= total
    m = int(np.argmax(w))
    if w[m] > CAP:
        rest = w.sum() - w[m] + outside
        scale = (1.0 - CAP) / rest
        w *= scale
        outside *= scale
        w[m] = CAP
    return w, outside, m


class Reference:
    """The workload and the tick's state, stepped one tick at a time."""

    def __init__(self, n: int) -> None:
        self.n = n
        angles = 2 * np.pi * np.arange(n) / n
        self.objects = np.stack([0.5 + 0.4 * np.cos(angles), 0.4 * np.sin(angles), np.full(n, 0.05)], axis=1)
        self.weights = np.full(n, 1.0 / n)
        self.outside = 0.0
        self.mean = np.zeros((n, 3))
        self.ring = np.zeros((WINDOW, 3))
        self.window_sum = np.zeros(3)
        self.ee = np.array(START_M)
        self.held = -1
        self.aligned = None  # None: unknown; True: some cos ≥ 0; False: none aligned
        self.assisted_last = False
        self.k = 0
        # Per tick's dt: the first tick has none (dt = 0), as in the Rust controller.
        self.steps = [
            (-math.expm1(-dt / 0.5), BETA_PER_S * dt, REST_PER_S * dt, -math.expm1(-SWITCH_RATE_PER_S * dt))
            for dt in (0.0, DT_S)
        ]

    def step(self) -> int:
        """One tick of the workload; returns the nanoseconds the tick itself took."""
        k, n, objects, ee = self.k, self.n, self.objects, self.ee
        a_h = workload_input(k, ee, objects[0])
        step, beta, rest_beta, share = self.steps[min(k, 1)]
        weights, outside, mean, window_sum = self.weights, self.outside, self.mean, self.window_sum
        held, aligned, assisted_last, ring = self.held, self.aligned, self.assisted_last, self.ring
        start = time.perf_counter_ns()
        # --- the tick ---
        slot = k % WINDOW
        if k >= WINDOW:
            window_sum -= ring[slot]
        ring[slot] = a_h
        window_sum += a_h
        smoothed = window_sum / min(k + 1, WINDOW)
        active = a_h @ a_h >= IDLE_M_PER_S**2
        s2 = smoothed @ smoothed
        unit = smoothed / math.sqrt(s2) if s2 >= 1e-24 else None
        error = objects - ee
        dist = np.sqrt(np.einsum("ij,ij->i", error, error))
        speed = np.minimum(GAIN_PER_S * dist, MAX_SPEED)
        moving = dist > MIN_NORM
        a_r = np.where(moving[:, None], error * (speed / np.where(moving, dist, 1.0))[:, None], 0.0)
        fresh = ~mean.any(axis=1)
        mean = np.where(fresh[:, None], a_r, mean * (1.0 - step) + a_r * step)
        if active and unit is not None:
            cos = np.where(moving, np.clip(error @ unit / np.where(moving, dist, 1.0), -1, 1), np.nan)
            m2 = np.einsum("ij,ij->i", mean, mean)
            defined = m2 >= 1e-24
            evidence = np.where(defined, np.clip(mean @ unit / np.sqrt(np.where(defined, m2, 1.0)), -1, 1), 0.0)
            aligned = bool((cos >= 0).any())
            weights, outside, top = reweigh(weights, outside, np.exp(beta * (evidence - 1.0)), math.exp(-beta))
            weights = (1.0 - share) * weights + share * (1.0 - outside) / n
            top = int(np.argmax(weights))
        elif active:
            aligned = False
            top = int(np.argmax(weights))
        else:
            top = int(np.argmax(weights))
            if not assisted_last:
                off = objects - ee
                at = np.einsum("ij,ij->i", off, off) <= REST_RADIUS_M**2
                if at.any():
                    weights, outside, top = reweigh(weights, outside, np.exp(rest_beta * (at - 1.0)), math.exp(-rest_beta))
        if held >= 0 and held != top and weights[top] <= (1.0 + MAP_MARGIN) * weights[held]:
            top = held
        held = top
        if aligned and weights[top] > CONFIDENCE:
            command = ALPHA * a_r[top] + (1.0 - ALPHA) * a_h
            assisted_last = True
        else:
            command = a_h
            assisted_last = False
        # ---
        elapsed = time.perf_counter_ns() - start
        self.weights, self.outside, self.mean, self.aligned = weights, outside, mean, aligned
        self.held, self.assisted_last = held, assisted_last
        ee = ee + command * DT_S
        self.k += 1
        if self.k % CYCLE_TICKS == 0:
            ee = np.array(START_M)
        self.ee = ee
        return elapsed


def serve(n: int, warmup: int) -> None:
    """Runs blocks of ticks on request, so a caller can interleave them with its own: reads
    `run K [S]` (runs untimed ticks for S seconds, so the core is at speed again, then prints the
    K timed ticks' nanoseconds) or `weights` (prints the belief) per line."""
    reference = Reference(n)
    for _ in range(warmup):
        reference.step()
    for line in sys.stdin:
        words = line.split()
        if words[:1] == ["run"]:
            settle_until = time.perf_counter() + (float(words[2]) if len(words) > 2 else 0.0)
            while time.perf_counter() < settle_until:
                reference.step()
            samples = [reference.step() for _ in range(int(words[1]))]
            print(json.dumps({"samples_ns": samples}), flush=True)
        elif words[:1] == ["weights"]:
            print(json.dumps({"numpy": np.__version__, "ticks": reference.k, "weights": reference.weights.tolist()}), flush=True)


def main() -> None:
    if sys.argv[1:2] == ["serve"]:
        serve(int(sys.argv[2]), int(sys.argv[3]))
        return
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 32
    ticks = int(sys.argv[2]) if len(sys.argv) > 2 else 20000
    warmup = int(sys.argv[3]) if len(sys.argv) > 3 else 2000
    reference = Reference(n)
    for _ in range(warmup):
        reference.step()
    samples = np.array([reference.step() for _ in range(ticks)])
    samples.sort()
    print(json.dumps({
        "bench": "tick-numpy",
        "particles": n,
        "ticks": ticks,
        "warmup": warmup,
        "numpy": np.__version__,
        "p50_ns": int(samples[(len(samples) - 1) // 2]),
        "p99_ns": int(samples[(len(samples) - 1) * 99 // 100]),
        "weights": reference.weights.tolist(),
    }))


if __name__ == "__main__":
    main()
