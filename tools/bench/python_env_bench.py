#!/usr/bin/env python3
"""Environment steps per second from Python against the C++ env, measured in one run.

    cmake --build --preset host --target sim_bench slowfeat_python
    /usr/bin/python3 tools/bench/python_env_bench.py [--build build/host] [--reps 5] [--seconds 1]

Measures, with uniformly random actions drawn beforehand (not timed) on the 16 primary
configurations sim_bench uses (sample_configs("primary", 16, 2024)):
  C++   bench/sim_bench BM_EnvStep (task 0): Env::step, resets excluded from the timing
  TwinEnv.step in a Python loop, reset at each episode end (included)
  TwinVecEnv(8).step, threads 1 and 2, copy=True (new arrays per step) and copy=False (views);
  autoresets happen inside step and are included
and prints each median over --reps repetitions with the ratio to the C++ env's steps/s, all
wall-clock (run it on a quiet machine: other processes lower every figure).
"""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np


def median_rate(fn, reps):
    rates = [fn() for _ in range(reps)]
    return float(np.median(rates)), min(rates), max(rates)


def cpp_env_steps_per_second(build, reps, seconds):
    out = subprocess.run([os.path.join(build, "bench", "sim_bench"), "--benchmark_filter=BM_EnvStep/task:0$",
                          f"--benchmark_repetitions={reps}", f"--benchmark_min_time={seconds}",
                          "--benchmark_format=json"], capture_output=True, text=True, check=True).stdout
    # Wall-clock rates on both sides (Google Benchmark's items_per_second divides by CPU time).
    scale = {"ns": 1e9, "us": 1e6, "ms": 1e3, "s": 1.0}
    rates = [scale[b["time_unit"]] / b["real_time"] for b in json.loads(out)["benchmarks"]
             if b.get("run_type") == "iteration"]
    return float(np.median(rates)), min(rates), max(rates)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build/host")
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=1.0, help="minimum time per repetition")
    args = parser.parse_args()
    sys.path.insert(0, os.path.join(args.build, "python"))
    import slowfeat

    configs = slowfeat.sample_configs("primary", 16, 2024)
    rng = np.random.default_rng(1)
    actions = rng.integers(0, slowfeat.NUM_ACTIONS, size=1 << 20)

    def twin_env():
        env = slowfeat.TwinEnv("primary", configs=configs, seed=0)
        env.reset()
        step, reset = env.step, env.reset
        n, i, start = 0, 0, time.perf_counter()
        while True:
            for _ in range(1000):
                _, _, terminated, truncated, _ = step(int(actions[i]))
                i = (i + 1) & (len(actions) - 1)
                if terminated or truncated:
                    reset()
            n += 1000
            elapsed = time.perf_counter() - start
            if elapsed >= args.seconds:
                return n / elapsed

    def vec_env(threads, copy):
        def run():
            vec = slowfeat.TwinVecEnv(8, "primary", configs=configs, seed=0, threads=threads, copy=copy)
            vec.reset()
            batches = actions[: (len(actions) // 8) * 8].reshape(-1, 8)
            n, i, start = 0, 0, time.perf_counter()
            while True:
                for _ in range(200):
                    vec.step(batches[i])
                    i = (i + 1) % len(batches)
                n += 200 * 8
                elapsed = time.perf_counter() - start
                if elapsed >= args.seconds:
                    return n / elapsed
        return run

    cpp = cpp_env_steps_per_second(args.build, args.reps, args.seconds)
    rows = [("C++ Env::step (sim_bench BM_EnvStep/task:0)", cpp),
            ("TwinEnv.step", median_rate(twin_env, args.reps))]
    for threads in (1, 2):
        for copy in (True, False):
            rows.append((f"TwinVecEnv(8, threads={threads}, copy={copy}).step",
                         median_rate(vec_env(threads, copy), args.reps)))
    load = os.getloadavg()[0]
    print(f"environment steps per second, medians of {args.reps} x >= {args.seconds} s (load average {load:.1f})")
    print(f"{'':52s} {'steps/s':>10s} {'(min-max)':>22s} {'vs C++':>7s}")
    for name, (med, lo, hi) in rows:
        print(f"{name:52s} {med:10.0f} ({lo:9.0f}-{hi:9.0f}) {med / cpp[0]:6.2f}x")


if __name__ == "__main__":
    main()
