"""The speed goals of the Python package (docs/python.md, "Speed"), measured in one process, one after
another: Gymnasium's own Acrobot-v1, a single dpbench environment's step on `.unwrapped`, the
4096-environment vector environment, and `dpbench run` of a scenario of zero-torque runs on all cores.

    python python/benches/bench_envs.py [--dpbench target/release/dpbench] [--seconds 3]
"""

import argparse
import os
import pathlib
import re
import subprocess
import tempfile
import time

import gymnasium as gym
import numpy as np

import dpbench  # noqa: F401

REPO = pathlib.Path(__file__).resolve().parents[2]


def rate(step, seconds, per_call=1):
    """Calls of `step` per second over about `seconds` (after a warm-up), times `per_call`."""
    for _ in range(10):
        step()
    n, start = 0, time.perf_counter()
    while True:
        for _ in range(50):
            step()
        n += 50
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return n * per_call / elapsed


def gymnasium_acrobot(seconds):
    env = gym.make("Acrobot-v1").unwrapped
    env.reset(seed=0)
    a = 1

    def step():
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()

    return rate(step, seconds)


def single(seconds):
    env = gym.make("dpbench/Acrobot-v0").unwrapped
    env.reset(seed=0)
    a = np.zeros(1)

    def step():
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()

    return rate(step, seconds)


def vector(seconds, n, copy):
    vec = gym.make_vec("dpbench/Acrobot-v0", num_envs=n, vectorization_mode="vector_entry_point", copy=copy)
    vec.reset(seed=0)
    a = np.zeros((n, 1))
    return rate(lambda: vec.step(a), seconds, per_call=n)


def dpbench_run(binary, runs):
    """Steps per second of `dpbench run` over `runs` zero-torque runs of the acrobot (10 s at 2 ms each),
    all cores: by the run's own summary (the whole job) and by the sum of its simulation wall times."""
    model = REPO / "scenarios" / "models" / "design_C.0_model_3.0_leaderboard.toml"
    zero = REPO / "controllers" / "common" / "zero.toml"
    values = ", ".join(repr(0.9 + 0.2 * i / (runs - 2)) for i in range(runs - 1))
    with tempfile.TemporaryDirectory() as tmp:
        s = pathlib.Path(tmp) / "zero.toml"
        s.write_text(
            f"""version = "v1"
seed = 1
[simulation]
integrator = "rk4"
dt = 0.002
t_final = 10.0
x0 = [0.0, 0.0, 0.0, 0.0]
[success]
check = "any_state"
eps = [0.1, 0.1, 0.5, 0.5]
[[robots]]
robot = "acrobot"
model = "{model}"
controllers = ["{zero}"]
[criteria.model]
parameters = ["m1r1"]
[criteria.model.grids]
m1r1 = [{values}]
"""
        )
        p = subprocess.run(
            [binary, "run", s, "--out", pathlib.Path(tmp) / "out", "--no-journal"], capture_output=True, text=True, check=True
        )
        m = re.search(r": (\d+) runs in ([0-9.]+) s", p.stderr)
        n, secs = int(m.group(1)), float(m.group(2))
        import pyarrow.parquet as pq

        walls = pq.read_table(pathlib.Path(tmp) / "out" / "timings.parquet").column("wall_time_s").to_numpy()
        steps = n * 5000
        return n, steps / secs, steps / (walls.sum() / os.cpu_count())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dpbench", default=str(REPO / "target" / "release" / "dpbench"))
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--envs", type=int, default=4096)
    a = ap.parse_args()
    print(f"cores {os.cpu_count()}, load average {os.getloadavg()}")
    acro = gymnasium_acrobot(a.seconds)
    print(f"gymnasium Acrobot-v1, one env:           {acro:12.0f} steps/s")
    one = single(a.seconds)
    print(f"dpbench Acrobot-v0 .unwrapped.step:      {one:12.0f} steps/s = {1e6 / one:.2f} µs/step")
    v = vector(a.seconds, a.envs, True)
    print(f"dpbench vector env, {a.envs} envs:          {v:12.0f} env-steps/s = {v / acro:.0f}× Acrobot-v1")
    vc = vector(a.seconds, a.envs, False)
    print(f"the same with copy=False:                {vc:12.0f} env-steps/s")
    n, job, sim = dpbench_run(a.dpbench, a.envs)
    print(f"dpbench run, {n} zero-torque runs:       {job:12.0f} steps/s (whole job), {sim:.0f} (simulation only)")
    print(f"vector env / dpbench run:                {v / job:12.2f} (whole job), {v / sim:.2f} (simulation only)")
    print(f"load average after {os.getloadavg()}")


if __name__ == "__main__":
    main()
