#!/usr/bin/env python3
"""dpbench's SAC+LQR (the built-in `type = "sac_lqr"`, docs/controllers.md) in numpy, served with
dpbench_client.serve_batch under protocol 2: one vectorised call per control step for a whole batch.

- The SAC actor is read from the shipped safetensors file by hand (8-byte little-endian header length, a JSON
  header naming each tensor's dtype, shape and byte range, then the raw little-endian tensors); the layer
  shapes come from the header (`actor.latent_pi.{0,2,...}`, `actor.mu`), so a retrained policy of another
  width loads as well. The observation convention and scales come from config.json:
  o = [((q1 mod 2pi) - pi)/pi, ((q2 mod 2pi) - pi)/pi, clip(dq1, +-v)/v, clip(dq2, +-v)/v], u = tau*tanh(mu(o))
  on the actuated joint. The arithmetic is float64 on the float32 weights, as the built-in's.
- The LQR stage is examples/python_lqr's design (the built-in's bits) and control law.
- The switching rule is the built-in's: the LQR's cost-to-go V = e'Se with the configured angle wrap; the
  acrobot goes one way into LQR when V < enter*rho, the pendubot into LQR when V < enter*rho and back to SAC
  when V > leave*rho.

Usage: python3 sac_lqr.py [config.json] [--blas]
  --blas: hidden layers by numpy's matrix product (BLAS summation order: fastest, but a torque may differ
  from the built-in's in the last bits); default: the built-in's summation order, term by term.
"""

import json
import math
import os
import struct
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "python_lqr"))
import lqr  # noqa: E402  (examples/python_lqr: the LQR design and control law)

PI, TAU = math.pi, math.tau
DTYPES = {"F32": "<f4", "F64": "<f8"}


def log(msg):
    sys.stderr.write("python_sac_lqr: %s\n" % msg)
    sys.stderr.flush()


def read_safetensors(path):
    """{name: float64 array} of a safetensors file."""
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack_from("<Q", data, 0)
    header = json.loads(data[8 : 8 + n])
    tensors = {}
    for name, info in header.items():
        if name == "__metadata__":
            continue
        if info["dtype"] not in DTYPES:
            raise ValueError("%s: tensor %s has dtype %s, expected F32 or F64" % (path, name, info["dtype"]))
        begin, end = info["data_offsets"]
        a = np.frombuffer(data, DTYPES[info["dtype"]], offset=8 + n + begin, count=(end - begin) // (
            4 if info["dtype"] == "F32" else 8))
        tensors[name] = a.astype(np.float64).reshape(info["shape"])  # f32 -> f64 is exact
    return tensors


class Actor:
    """The SB3 actor's deterministic path: ReLU hidden layers, then the mu head."""

    def __init__(self, path, blas):
        t = read_safetensors(path)
        self.layers = []
        k = 0
        while "actor.latent_pi.%d.weight" % k in t:
            self.layers.append((t["actor.latent_pi.%d.weight" % k], t["actor.latent_pi.%d.bias" % k]))
            k += 2
        self.mu = (t["actor.mu.weight"], t["actor.mu.bias"])
        width = 4
        for w, b in self.layers + [self.mu]:
            if w.shape[1] != width or b.shape != (w.shape[0],):
                raise ValueError("%s: layer shapes %s do not chain from 4 inputs" % (path, w.shape))
            width = w.shape[0]
        if width != 1:
            raise ValueError("%s: the actor has %d actions, expected 1" % (path, width))
        self.blas = blas
        self.shape = [4] + [w.shape[0] for w, _ in self.layers] + [1]

    @staticmethod
    def dense_sequential(X, w, b):
        """y_i = (((b_i + w_i0 x_0) + w_i1 x_1) + ...): the built-in's order of operations, term by term."""
        Y = np.repeat(b[None, :], len(X), axis=0)
        wt = w.T.copy()
        for j in range(w.shape[1]):
            Y += X[:, j : j + 1] * wt[j]
        return Y

    def mu_of(self, O):
        dense = (lambda X, w, b: X @ w.T + b) if self.blas else self.dense_sequential
        H = O
        for w, b in self.layers:
            H = np.maximum(dense(H, w, b), 0.0)
        return dense(H, *self.mu)[:, 0]


def wrap_diff_angle(q):
    w = np.mod(q, TAU)
    big = np.abs(w) > PI
    while big.any():
        w = np.where(big, w - TAU, w)
        big = np.abs(w) > PI
    return w


class SacLqr:
    def __init__(self, config, blas):
        self.config = config
        self.blas = blas
        self.actors = {}
        self.designs = lqr.Designs(lqr.load_weights(os.path.join(HERE, "weights.json")))
        self.batch = None

    def on_reset(self, msg):
        robot = msg["robot"]
        if robot not in self.config:
            raise ValueError("no configuration for robot %r" % (robot,))
        c = self.config[robot]
        if robot not in self.actors:
            self.actors[robot] = Actor(os.path.join(HERE, c["policy"]), self.blas)
            log("%s actor %s, %s summation" % (robot, self.actors[robot].shape, "BLAS" if self.blas else "sequential"))
        law = self.designs.controller(robot, msg["model"], msg["torque_limit"]).law
        s, _ = self.designs.design(robot, {k: float(msg["model"][k]) for k in lqr.MODEL_KEYS})
        sw = c["switching"]
        rho = float(c["rho"])
        self.batch = {
            "robot": robot,
            "act": lqr.ACTUATED[robot],
            "actor": self.actors[robot],
            "law": law,
            "S": s,
            "enter": sw["enter"] * rho,
            "leave": sw["leave"] * rho if sw["rule"] == "hysteresis" else None,
            "wrap": sw["wrap"],
            "tau": float(c["torque_scale"]),
            "v": float(c["velocity_scale"]),
            "lqr": np.zeros(len(msg["runs"]), dtype=bool),  # per run id: the LQR stage is active
        }

    def cost_to_go(self, X):
        b = self.batch
        g0, g1 = lqr.GOAL[0], lqr.GOAL[1]
        if b["wrap"] == "top":  # wrap_top(x) - goal
            e0 = np.mod(X[:, 0], TAU) - g0
            e1 = (np.mod(X[:, 1] + PI, TAU) - PI) - g1
        else:  # wrap_diff(x - goal)
            e0 = wrap_diff_angle(X[:, 0] - g0)
            e1 = wrap_diff_angle(X[:, 1] - g1)
        e2, e3 = X[:, 2] - 0.0, X[:, 3] - 0.0
        S = b["S"]
        p = [S[i][0] * e0 + S[i][1] * e1 + S[i][2] * e2 + S[i][3] * e3 for i in range(4)]
        return (e0 * p[0] + e2 * p[2]) + (e1 * p[1] + e3 * p[3])

    def policy(self, t, X, ids):
        b = self.batch
        on = b["lqr"][ids]
        V = self.cost_to_go(X)
        if b["leave"] is None:
            on = on | (V < b["enter"])
        else:
            on = np.where(on, ~(V > b["leave"]), V < b["enter"])
        b["lqr"][ids] = on
        U = np.zeros((len(ids), 2))
        sac = ~on
        if sac.any():
            Xs = X[sac]
            v = b["v"]
            O = np.empty((len(Xs), 4))
            O[:, 0] = (np.mod(Xs[:, 0], TAU) - PI) / PI
            O[:, 1] = (np.mod(Xs[:, 1], TAU) - PI) / PI
            O[:, 2] = np.clip(Xs[:, 2], -v, v) / v
            O[:, 3] = np.clip(Xs[:, 3], -v, v) / v
            mu = b["actor"].mu_of(O)
            U[sac, b["act"]] = [b["tau"] * math.tanh(m) for m in mu.tolist()]  # libm's tanh, as the built-in
        for j in np.flatnonzero(on):
            x = X[j]
            U[j] = b["law"](float(x[0]), float(x[1]), float(x[2]), float(x[3]))
        return U


def main(argv):
    args = [a for a in argv[1:] if not a.startswith("--")]
    path = args[0] if args else os.path.join(HERE, "config.json")
    with open(path, encoding="utf-8") as f:
        config = json.load(f)
    from dpbench_client import serve_batch

    ctrl = SacLqr(config, "--blas" in argv)
    return serve_batch(ctrl.policy, on_reset=ctrl.on_reset)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
