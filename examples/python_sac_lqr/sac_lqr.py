#!/usr/bin/env python3
"""dpbench's SAC+LQR (the built-in `type = "sac_lqr"`, docs/controllers.md) in numpy, served with
dpbench_client.serve_batch under protocol 2: one vectorised call per control step for a whole batch.

- The SAC actor is read from the shipped safetensors file by hand (8-byte little-endian header length, a JSON
  header naming each tensor's dtype, shape and byte range, then the raw little-endian tensors); the layer
  shapes come from the header (`actor.latent_pi.{0,2,...}`, `actor.mu`), so a retrained policy of another
  width loads as well. The observation convention and scales come from config.json:
  o = [((q1 mod 2pi) - pi)/pi, ((q2 mod 2pi) - pi)/pi, clip(dq1, +-v)/v, clip(dq2, +-v)/v], u = tau*tanh(mu(o))
  on the actuated joint. The arithmetic is float64 on the float32 weights, as the built-in's.
- The LQR stage is examples/python_lqr's design (the built-in's bits) and control law, evaluated for all the
  runs in LQR at once, element by element in the scalar law's order (the same bits).
- The switching rule is the built-in's: the LQR's cost-to-go V = e'Se with the configured angle wrap; the
  acrobot goes one way into LQR when V < enter*rho, the pendubot into LQR when V < enter*rho and back to SAC
  when V > leave*rho. V too is summed in the built-in's order.
- A policy trained with history (`[env] history = k`, config.json's "history" and "history_dt") reads
  [o, o(t-h), ..., o(t-k*h), a(t-h), ..., a(t-k*h)], h = history_dt: per run a ring of the last k*h/dt
  observations and actions, every (h/dt)-th read; at a run's first SAC step and after a step the SAC did
  not get (the time is not the last SAC step's plus dt), the past observations are the current one and
  the past actions 0. The built-in's rule, with its float operations.
- Every step works on whole arrays: no Python loop over runs (but one, for libm's tanh, under --exact).

Usage: python3 sac_lqr.py [config.json] [--exact]
  default: each actor layer is one matrix product (BLAS, its own summation order) and tanh is numpy's: a
  torque may differ from the built-in's in the last bits, which can flip a run on the edge of success.
  --exact: the built-in's summation order, term by term (one numpy operation per layer input), and libm's
  tanh: every torque has the built-in's bits, at about 3.5 times the CPU time.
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

    def __init__(self, path, exact, inputs=4):
        t = read_safetensors(path)
        layers = []
        k = 0
        while "actor.latent_pi.%d.weight" % k in t:
            layers.append((t["actor.latent_pi.%d.weight" % k], t["actor.latent_pi.%d.bias" % k]))
            k += 2
        layers.append((t["actor.mu.weight"], t["actor.mu.bias"]))
        width = inputs
        for w, b in layers:
            if w.shape[1] != width or b.shape != (w.shape[0],):
                raise ValueError("%s: layer shapes %s do not chain from %d inputs (4 + 5 * history)" % (
                    path, w.shape, inputs))
            width = w.shape[0]
        if width != 1:
            raise ValueError("%s: the actor has %d actions, expected 1" % (path, width))
        self.exact = exact
        self.wt = [np.ascontiguousarray(w.T) for w, _ in layers]  # (inputs, outputs): H @ wt
        self.b = [b for _, b in layers]
        self.out = []  # per layer: an output buffer, rows for the largest batch so far
        self.shape = [inputs] + [w.shape[0] for w, _ in layers]

    def buffers(self, n):
        if not self.out or len(self.out[0]) < n:
            self.out = [np.empty((n, wt.shape[1])) for wt in self.wt]
        return [y[:n] for y in self.out]

    def mu_of(self, O):
        """mu (n,) of observations O (n, 4); a view into a buffer the next call overwrites.

        Each row's bits depend on that row alone, not on the other runs in the batch (which change with
        shards and resumes): the default mode never hands the BLAS a one-row product (gemv, whose sums
        run in another order than gemm's), and sums the one-output head row by row (einsum)."""
        if len(O) == 1 and not self.exact:
            return self.mu_of(np.concatenate([O, O]))[:1]
        H = O
        last = len(self.wt) - 1
        for k, (wt, b, Y) in enumerate(zip(self.wt, self.b, self.buffers(len(O)))):
            if self.exact:
                dense_sequential(H, wt, b, Y)
            elif wt.shape[1] == 1:
                np.einsum("ij,j->i", H, wt[:, 0], out=Y[:, 0])
                Y += b
            else:  # one matrix product per layer (BLAS: its own summation order)
                np.matmul(H, wt, out=Y)
                Y += b
            if k < last:
                np.maximum(Y, 0.0, out=Y)
            H = Y
        return H[:, 0]

    def rows_independent(self):
        """Whether the actor gives every row the same bits in batches of any size and place (checked on
        random observations): true of the BLAS dpbench was measured with (OpenBLAS)."""
        O = np.random.default_rng(0).uniform(-1.0, 1.0, (300, self.shape[0]))
        alone = np.array([self.mu_of(O[i : i + 1])[0] for i in range(len(O))])
        return all(
            np.array_equal(self.mu_of(O[i : i + m]), alone[i : i + m])
            for m in (2, 3, 7, 16, 64, 100, 257)
            for i in (0, 1, 5, 300 - m)
        )


def dense_sequential(X, wt, b, Y):
    """Y_i = (((b_i + w_i0 x_0) + w_i1 x_1) + ...): the built-in's order of operations, one numpy
    operation per input over the whole batch (wt: the weights transposed)."""
    Y[...] = b
    for j in range(len(wt)):
        Y += X[:, j : j + 1] * wt[j]


def quadratic(E, S):
    """e'(S e) for the columns e of E (4, n), summed as nalgebra does (and lqr.py): p_i = ((s_i0 e_0 +
    s_i1 e_1) + s_i2 e_2) + s_i3 e_3, then (e_0 p_0 + e_2 p_2) + (e_1 p_1 + e_3 p_3). Every element sees
    the operations of the scalar code, so the bits are the same."""
    M = S[:, :, None] * E  # M[i, j, r] = s_ij e_jr
    P = ((M[:, 0] + M[:, 1]) + M[:, 2]) + M[:, 3]
    Q = E * P
    return (Q[0] + Q[2]) + (Q[1] + Q[3])


def wrap_diff_angle(q):
    """The built-in's wrap of an angle difference: q mod 2pi, minus 2pi where that is above pi (once is
    enough: the remainder is in [0, 2pi])."""
    w = np.mod(q, TAU)
    np.subtract(w, TAU, out=w, where=w > PI)
    return w


class LqrBatch:
    """examples/python_lqr's control law (lqr.make_law, the built-in's) on many states at once, element
    by element in the scalar law's order of operations, so every torque has the scalar law's bits:
    e = [wrap(q - q*), dq], u = -K e clipped to the limit, failure_value where e'Se > cut."""

    def __init__(self, s, k, weights, limits, act):
        _, _, cut, fail = weights
        self.S, self.K = np.array(s, dtype=float), np.array(k, dtype=float)[:, None]
        self.goal = np.array(lqr.GOAL[:2])[:, None]
        self.cut, self.act, self.lim = cut, act, limits[act]
        self.fail_u = (lqr.clip(fail, limits[0]), lqr.clip(fail, limits[1]))

    def __call__(self, XT, U, rows):
        """Write the torques of the states XT (4, k) into the rows `rows` of U (n, 2)."""
        E = XT.copy()
        E[:2] = np.mod(E[:2] - self.goal + PI, TAU) - PI  # wrap_pm_pi, as the law's floored %
        KE = E * self.K
        u = -(((KE[0] + KE[1]) + KE[2]) + KE[3])
        lim = self.lim
        U[rows, self.act] = np.where(u > lim, lim, np.where(u < -lim, -lim, u))
        fail = quadratic(E, self.S) > self.cut
        if fail.any():
            U[rows[fail]] = self.fail_u


class SacLqr:
    def __init__(self, config, exact):
        self.config = config
        self.exact = exact
        self.actors = {}
        self.designs = lqr.Designs(lqr.load_weights(os.path.join(HERE, "weights.json")))
        self.batch = None

    def on_reset(self, msg):
        robot = msg["robot"]
        if robot not in self.config:
            raise ValueError("no configuration for robot %r" % (robot,))
        c = self.config[robot]
        hist = int(c.get("history", 0))
        if robot not in self.actors:
            self.actors[robot] = Actor(os.path.join(HERE, c["policy"]), self.exact, 4 + 5 * hist)
            how = "built-in summation order, libm tanh" if self.exact else "matrix products (BLAS), numpy tanh"
            log("%s actor %s, %s" % (robot, self.actors[robot].shape, how))
            if not self.exact and not self.actors[robot].rows_independent():
                log("warning: this BLAS gives a row of a matrix product bits that depend on the other rows: "
                    "a run's torques may depend on the runs that share its batch (shards, resumes); "
                    "--exact does not")
        self.designs.controller(robot, msg["model"], msg["torque_limit"])  # checks the reset's fields
        s, k = self.designs.design(robot, {key: float(msg["model"][key]) for key in lqr.MODEL_KEYS})
        limits = [float(v) for v in msg["torque_limit"]]
        sw = c["switching"]
        rho = float(c["rho"])
        dt = float(msg["dt"])
        n = len(msg["runs"])
        stride = 0
        if hist > 0:
            h = float(c["history_dt"])
            stride = round(h / dt)
            if not (h > 0 and stride >= 1 and abs(stride * dt - h) <= 1e-9 * h):
                raise ValueError("history_dt %r is not a positive whole multiple of the step %r" % (h, dt))
        self.batch = {
            "act": lqr.ACTUATED[robot],
            "actor": self.actors[robot],
            "law": LqrBatch(s, k, self.designs.weights[robot], limits, lqr.ACTUATED[robot]),
            "S": np.array(s, dtype=float),
            "enter": sw["enter"] * rho,
            "leave": sw["leave"] * rho if sw["rule"] == "hysteresis" else None,
            "wrap": sw["wrap"],
            "tau": float(c["torque_scale"]),
            "v": float(c["velocity_scale"]),
            "lqr": np.zeros(n, dtype=bool),  # per run id: the LQR stage is active
            # history: k past observations and actions, `stride` steps apart; per run id a ring of the
            # last k * stride SAC steps' [o, a], the slot written next, and the time of the last SAC step
            "k": hist,
            "stride": stride,
            "dt": dt,
            "ring": np.zeros((n, hist * stride, 5)),
            "pos": np.zeros(n, dtype=np.int64),
            "last_t": np.full(n, np.nan),
        }

    def cost_to_go(self, XT):
        """The switching rule's V = e'Se with the configured angle wrap, for the states XT (4, n)."""
        b = self.batch
        E = XT.copy()  # the velocities' goal is 0: x - 0 changes no bit
        if b["wrap"] == "top":  # wrap_top(x) - goal
            E[0] = np.mod(XT[0], TAU) - lqr.GOAL[0]
            E[1] = (np.mod(XT[1] + PI, TAU) - PI) - lqr.GOAL[1]
        else:  # wrap_diff(x - goal)
            E[:2] = wrap_diff_angle(XT[:2] - np.array(lqr.GOAL[:2])[:, None])
        return quadratic(E, b["S"])

    def policy(self, t, X, ids):
        """The torques U (n, 2) of the runs `ids` at the measured states X (n, 4)."""
        b = self.batch
        XT = np.ascontiguousarray(X.T)  # one row per state component: the elementwise work runs along rows
        on = b["lqr"][ids]
        V = self.cost_to_go(XT)
        if b["leave"] is None:
            on |= V < b["enter"]
        else:
            on = np.where(on, ~(V > b["leave"]), V < b["enter"])
        b["lqr"][ids] = on
        U = np.zeros((len(ids), 2))
        sac = np.flatnonzero(~on)
        if len(sac):
            Xs = XT[:, sac] if len(sac) < len(ids) else XT
            v = b["v"]
            OT = np.empty_like(Xs)
            OT[:2] = (np.mod(Xs[:2], TAU) - PI) / PI
            OT[2:] = np.clip(Xs[2:], -v, v) / v
            if b["k"] == 0:
                mu = b["actor"].mu_of(OT.T)
            else:
                runs = np.asarray(ids)[sac]
                mu = self.with_history(t, OT, runs)
            if self.exact:  # libm's tanh, as the built-in
                A = np.array([math.tanh(m) for m in mu.tolist()])
            else:
                A = np.tanh(mu)
            U[sac, b["act"]] = b["tau"] * A
            if b["k"] > 0:
                ring, pos = b["ring"], b["pos"]
                ring[runs, pos[runs], :4] = OT.T
                ring[runs, pos[runs], 4] = A
                pos[runs] = (pos[runs] + 1) % ring.shape[1]
        if len(sac) < len(ids):
            rows = np.flatnonzero(on)
            b["law"](XT[:, rows] if len(sac) else XT, U, rows)
        return U


    def with_history(self, t, OT, runs):
        """mu of the SAC runs `runs` with their history: [o, o(t-h)..o(t-kh), a(t-h)..a(t-kh)] (the ring
        is refilled at rest where the run's last SAC step was not the previous step)."""
        b = self.batch
        k, s, dt, ring, pos, last_t = b["k"], b["stride"], b["dt"], b["ring"], b["pos"], b["last_t"]
        gap = ~(np.abs((t - last_t[runs]) - dt) <= 0.5 * dt)
        if gap.any():
            g = runs[gap]
            ring[g, :, :4] = OT.T[gap][:, None, :]
            ring[g, :, 4] = 0.0
        last_t[runs] = t
        n = ring.shape[1]
        I = np.empty((len(runs), 4 + 5 * k))
        I[:, :4] = OT.T
        for j in range(1, k + 1):
            E = ring[runs, (pos[runs] + n - j * s) % n]
            I[:, 4 * j : 4 * j + 4] = E[:, :4]
            I[:, 4 + 4 * k + j - 1] = E[:, 4]
        return b["actor"].mu_of(I)


def main(argv):
    flags = [a for a in argv[1:] if a.startswith("--")]
    args = [a for a in argv[1:] if not a.startswith("--")]
    if any(f != "--exact" for f in flags) or len(args) > 1:
        log("usage: sac_lqr.py [config.json] [--exact]")
        return 2
    path = args[0] if args else os.path.join(HERE, "config.json")
    with open(path, encoding="utf-8") as f:
        config = json.load(f)
    from dpbench_client import serve_batch

    ctrl = SacLqr(config, "--exact" in flags)
    return serve_batch(ctrl.policy, on_reset=ctrl.on_reset)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
