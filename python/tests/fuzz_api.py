"""Mutation fuzzing of the Python API (``docs/robustness-of-inputs.md``, kind ``python_api``): the
child process ``test_fuzz_api.py`` starts. ``python fuzz_api.py FIRST COUNT`` runs cases FIRST ..
FIRST+COUNT−1 and prints one line per case: ``start SEED`` before it, then ``done SEED VERDICT WHAT``
(JSON after ``done``) — so a case that kills the process or hangs is named by its ``start`` line.

A case is one seed: valid arguments of the environments (``gymnasium.make`` keyword arguments,
``reset`` seeds and options, actions, ``num_envs``) or of ``dpbench.run``, with one to three
mutations, then the calls. Every call must return, or raise a documented error (``ValueError``,
``TypeError``, ``OverflowError``, ``dpbench.DpbenchError``) whose message names what was wrong (the
environment, argument or key); anything else — a panic (``PanicException``), another exception type,
an error naming nothing — is a failure.
"""

import json
import math
import os
import pathlib
import random
import reprlib
import sys
import tempfile

REPO = pathlib.Path(__file__).resolve().parents[2]
ENVS = {"pendubot": "dpbench/Pendubot-v0", "acrobot": "dpbench/Acrobot-v0"}
EDGE_NUMBERS = [
    math.nan, math.inf, -math.inf, 1e308, 1e-320, -1, 0, -0.0, 2**32, 2**63 - 1, 2**63, 2**64, -(2**63), 10**23, 0.5, 7,
]
OTHER_VALUES = ["text", "", True, False, [], [[1.0]], {}, {"x": 1}, None, "\u043a\u043b\u044e\u0447", "../../nope"]
KEYS = [
    "model", "dt", "integrator", "episode_steps", "torque_limit", "x0", "start_noise", "frictionless", "randomise",
    "resets", "reward",
]


def base_kwargs(rng, robot):
    """Valid keyword arguments of the environment, one of the documented uses."""
    kind = rng.randrange(6)
    if kind == 0:
        return {}
    if kind == 1:  # the training environment
        return {"dt": 0.01, "torque_limit": 5.0, "episode_steps": 500, "frictionless": True, "start_noise": [0.01, 0.05]}
    if kind == 2:  # stage 2's domain randomisation
        return {
            "dt": 0.01,
            "episode_steps": 50,
            "randomise": {
                "measurement_noise": {"probability": 0.25, "range": [0.0, 0.5], "components": "vel"},
                "torque_noise": {"probability": 0.25, "range": [0.0, 1.1]},
                "response": {"probability": 0.25, "range": [0.1, 2.0]},
                "delay": {"probability": 0.25, "range": [0.0, 0.04], "mode": "posvel"},
                "model": {
                    "m1r1": {"probability": 0.2, "relative": [0.75, 1.25]},
                    "cf2": {"probability": 0.2, "absolute": [-0.2, 0.2]},
                    "Ir": {"probability": 0.2, "absolute": [0.0, 1e-4]},
                },
            },
        }
    if kind == 3:  # simulation v3's resets: 15 over 60 s, or 3 over 10 s (the jitter of 1 s fits both)
        if rng.random() < 0.5:
            return {"episode_steps": 30000, "resets": {}}
        return {"resets": {"count": 3, "jitter": 1.0, "kp": 10.0, "ki": 0.1, "kd": 1.0}}
    if kind == 4:
        return {"reward": {"q": [1.0, 0.0, 0.0, 0.0]}, "x0": [0.1, 0.0, 0.0, 0.0], "integrator": "euler"}
    model = "design_C.0_model_3.0_leaderboard" if robot == "acrobot" else "design_A.0_model_2.0_leaderboard"
    return {"model": model, "episode_steps": 100}


def paths(value, prefix=()):
    """Every (path, value) of a nested dict/list down to 8 levels, the root included."""
    out = [(prefix, value)]
    if len(prefix) > 8:
        return out
    if isinstance(value, dict):
        for k, v in value.items():
            out.extend(paths(v, prefix + (k,)))
    elif isinstance(value, list) and len(value) < 50:
        for i, v in enumerate(value):
            out.extend(paths(v, prefix + (i,)))
    return out


def replace(root, path, new):
    if not path:
        return new
    parent = root
    for p in path[:-1]:
        parent = parent[p]
    parent[path[-1]] = new
    return root


def deep(depth):
    value = 1.0
    for _ in range(depth):
        value = [value]
    return value


def mutate_value(rng, value):
    """One value swapped for another type, an edge number, an emptied or huge array, or deep nesting."""
    op = rng.randrange(5)
    if op == 0:
        return rng.choice(OTHER_VALUES)
    if op == 1:
        return rng.choice(EDGE_NUMBERS)
    if op == 2 and isinstance(value, list):
        if rng.random() < 0.3:
            return []
        return [value[0] if value else 1.0] * (10 ** rng.randint(3, 6))
    if op == 3:
        return deep(10 ** rng.randint(2, 5))
    return [value, value] if rng.random() < 0.5 else {"value": value}


def mutate_tree(rng, root):
    """One mutation of a nested dict: a key deleted, renamed or added, or a value mutated."""
    found = [(p, v) for p, v in paths(root)]
    path, value = rng.choice(found)
    op = rng.randrange(4)
    if op == 0 and path:
        parent = root
        for p in path[:-1]:
            parent = parent[p]
        if isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent.pop(path[-1])
        return root, f"deleted {list(path)}"
    if op == 1 and path and isinstance(path[-1], str):
        parent = root
        for p in path[:-1]:
            parent = parent[p]
        new = rng.choice([path[-1] + "_x", rng.choice(KEYS), "\u00e9" + path[-1]])
        parent[new] = parent.pop(path[-1])
        return root, f"renamed {list(path)} to {new!r}"
    if op == 2 and isinstance(value, dict):
        value[rng.choice(KEYS + ["unknown"])] = rng.choice(EDGE_NUMBERS + OTHER_VALUES)
        return root, f"added a key at {list(path)}"
    new = mutate_value(rng, value)
    return replace(root, path, new), f"{list(path)} = {short(new)}"


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxstring, _REPR.maxother = 3, 4, 4, 40, 40


def short(v):
    """A short repr, safe for deep and huge values."""
    return _REPR.repr(v)


def mutated_number(rng, valid, p=0.1):
    """``valid``, or with probability ``p`` an edge number or a value of another type."""
    return valid if rng.random() >= p else rng.choice(EDGE_NUMBERS + OTHER_VALUES)


def action(rng, limit, shape, bad):
    """A torque array in the action space, or (``bad``) an edge number or a value of another type or shape."""
    import numpy as np

    if not bad:
        return np.full(shape, rng.uniform(-limit, limit))
    if rng.random() < 0.4:
        return np.full(shape, rng.choice(EDGE_NUMBERS))
    return rng.choice([None, "text", [], [[1.0, 2.0]], np.zeros(3), np.array(["a"]), {"u": 1}, float("nan")])


class Case:
    """The calls of one seed, each named by what its error must mention."""

    def __init__(self, seed, tmp):
        self.rng = random.Random(seed)
        self.tmp = pathlib.Path(tmp)
        self.what = []

    def env_case(self, vector):
        import gymnasium

        rng = self.rng
        robot = rng.choice(list(ENVS))
        kwargs = base_kwargs(rng, robot)
        for _ in range(rng.choice([0, 0, 0, 0, 0, 0, 1, 1, 2, 3])):
            kwargs, m = mutate_tree(rng, {"k": kwargs})
            kwargs = kwargs.get("k") if isinstance(kwargs, dict) and isinstance(kwargs.get("k"), dict) else {}
            self.what.append(m)
        if rng.random() < 0.1:
            kwargs["model"] = self.mutated_model_file(robot)
        name = ENVS[robot]
        self.what.append(f"{'vector ' if vector else ''}{name} {short(kwargs)}")
        if vector:
            n = mutated_number(rng, rng.choice([1, 2, 5]))
            self.what.append(f"num_envs = {short(n)}")
            env = self.call(["num_envs", name, "keyword arguments"], lambda: gymnasium.make_vec(
                name, num_envs=n, vectorization_mode="vector_entry_point", **kwargs))
        else:
            env = self.call([name, "keyword arguments"], lambda: gymnasium.make(name, **kwargs).unwrapped)
        if env is None:
            return
        limit = env.single_action_space.high[0] if vector else env.action_space.high[0]
        shape = (env.num_envs, 1) if vector else (1,)
        for _ in range(rng.randint(1, 3)):
            seed = mutated_number(rng, rng.randrange(2**32))
            options = None if rng.random() < 0.6 else {"x0": [0.1, 0.0, 0.0, 0.0]}
            if options is not None and rng.random() < 0.3:
                options, m = mutate_tree(rng, options)
                self.what.append(f"options {m}")
            self.what.append(f"reset(seed={short(seed)}, options={short(options)})")
            if self.call(["seed", "options", "x0"], lambda: env.reset(seed=seed, options=options), ok=True) is None:
                continue
            steps = rng.randint(1, 40)
            bad = rng.randrange(steps) if rng.random() < 0.15 else -1
            for i in range(steps):
                a = action(rng, limit, shape, i == bad)
                out = self.call(["action", "reset"], lambda: env.step(a), ok=True)
                if out is None:
                    self.what.append(f"step({short(a)}) rejected")
                    break
                if not vector and (out[2] or out[3]):
                    break

    def run_case(self):
        import dpbench

        rng = self.rng
        model = REPO / "scenarios/models/design_A.0_model_2.0_leaderboard.toml"
        text = (
            f'version = "v1"\nseed = 3\nrepetitions = 1\n[simulation]\nt_final = 0.2\n[[robots]]\nrobot = "pendubot"\n'
            f'model = "{model}"\ncontrollers = ["{REPO / "controllers/pendubot/lqr.toml"}"]\n'
            "[criteria.u_noise]\nvalues = [0.1]\n"
        )
        if rng.random() < 0.3:
            lines = text.splitlines()
            del lines[rng.randrange(len(lines))]
            text = "\n".join(lines) + "\n"
            self.what.append("scenario line deleted")
        scenario = self.tmp / "fuzz.toml"
        scenario.write_text(text)
        target = scenario if rng.random() < 0.9 else rng.choice([self.tmp / "missing.toml", self.tmp, "/dev/null"])
        threads = mutated_number(rng, 1)
        only = ["controller=lqr"] if rng.random() < 0.6 else rng.choice(
            [["criterion=u_noise"], "robot=pendubot", ["nonsense"], ["controller="], ["=x"], [""], [1], "x" * 10000])
        resume = rng.choice([False, False, True, "yes"])
        self.what.append(f"run({short(str(target))}, threads={short(threads)}, only={short(only)}, resume={resume!r})")
        self.call(["scenario", "fuzz.toml", "missing.toml", "threads", "only", "resume", str(self.tmp), "/dev/null"],
                  lambda: dpbench.run(target, out=self.tmp / "out", threads=threads, only=only, resume=resume))

    def mutated_model_file(self, robot):
        name = "design_C.0_model_3.0_leaderboard.toml" if robot == "acrobot" else "design_A.0_model_2.0_leaderboard.toml"
        data = bytearray((REPO / "scenarios/models" / name).read_bytes())
        rng = self.rng
        if rng.random() < 0.5:
            for _ in range(rng.randint(1, 4)):
                data[rng.randrange(len(data))] = rng.randrange(256)
        else:
            data = data[: rng.randrange(len(data))]
        path = self.tmp / "model.toml"
        path.write_bytes(bytes(data))
        self.what.append("model file mutated")
        return str(path)

    def call(self, names, f, ok=False):
        """``f()``, or None when it raised a documented error naming one of ``names``; raises Failure else."""
        import dpbench

        try:
            return f()
        except (ValueError, TypeError, OverflowError, dpbench.DpbenchError) as e:
            message = str(e)
            if not any(n in message for n in names):
                raise Failure(f"{type(e).__name__} naming none of {names}: {short(message)}") from e
            self.rejected = True
            self.what.append(f"rejected: {type(e).__name__}: {short(message)}")
            return None
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as e:  # a PanicException derives from BaseException
            raise Failure(f"{type(e).__module__}.{type(e).__name__}: {short(str(e))}") from e


class Failure(Exception):
    pass


def run_one(seed):
    """The verdict of one case: ``accepted``, ``rejected`` or ``failure: why``."""
    with tempfile.TemporaryDirectory(prefix="dpbench-pyfuzz-") as tmp:
        case = Case(seed, tmp)
        case.rejected = False
        kind = case.rng.random()
        try:
            if kind < 0.08:
                case.run_case()
            else:
                case.env_case(vector=kind < 0.4)
        except Failure as f:
            return f"failure: {f}", case.what
        except Exception as e:  # the driver's own error (not a call's): reported, the next case runs
            return f"failure: in the fuzz driver: {type(e).__name__}: {short(str(e))}", case.what
        return ("rejected" if case.rejected else "accepted"), case.what


def main():
    first, count = int(sys.argv[1]), int(sys.argv[2])
    os.environ.setdefault("RAYON_NUM_THREADS", "2")
    import dpbench  # noqa: F401  (registers the environments)

    for seed in range(first, first + count):
        print(f"start {seed}", flush=True)
        verdict, what = run_one(seed)
        print("done " + json.dumps({"seed": seed, "verdict": verdict, "what": what}), flush=True)


if __name__ == "__main__":
    main()
