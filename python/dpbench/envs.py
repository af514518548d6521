"""The Gymnasium environments: thin Python halves over dpbench's engine (``dpbench._native``),
which steps the simulator's own episodes and writes observations, rewards and flags in place into
the numpy arrays allocated here (``docs/python.md``, "Gymnasium")."""

import json
import os
import reprlib

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _native

_NAMES = {"acrobot": "dpbench/Acrobot-v0", "pendubot": "dpbench/Pendubot-v0"}


# keyword arguments nest tables and arrays a few levels deep; deeper is an error, not a RecursionError
_MAX_DEPTH = 64
_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxdict, _SHORT.maxstring, _SHORT.maxother = 3, 6, 6, 40, 40


def _plain(v, depth=0):
    if depth > _MAX_DEPTH:
        raise ValueError(f"keyword arguments: nested deeper than {_MAX_DEPTH} levels")
    if isinstance(v, dict):
        return {str(k): _plain(x, depth + 1) for k, x in v.items() if x is not None}
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (list, tuple)):
        return [_plain(x, depth + 1) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    return v


def _options(kwargs):
    """The keyword arguments as the JSON object the engine reads (``None`` means the default)."""
    try:
        return json.dumps(_plain({k: v for k, v in kwargs.items() if v is not None}), allow_nan=True)
    except (TypeError, RecursionError) as e:  # a value JSON has no form for; numpy arrays nested too deep
        raise ValueError(f"keyword arguments: {e}") from None


def _floats(value, what, expected):
    """``value`` as a float64 array, or ValueError naming ``what`` and the ``expected`` shape."""
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError, RecursionError):
        raise ValueError(f"{what} {_SHORT.repr(value)}: expected {expected}") from None


def _integer(value, name, low, high):
    """``value`` as an int in ``low..=high`` (not a bool), or ValueError naming ``name`` and the range."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        raise ValueError(f"{name} = {_SHORT.repr(value)}: expected an integer in {low}..={high}")
    return int(value)


def _seed(seed, count=1):
    """``seed`` checked: None or an integer the ``count`` environments' seeds ``seed + i`` fit in 64 bits."""
    return None if seed is None else _integer(seed, "seed", 0, 2**64 - count)


def _x0(options, expected, allowed=("x0",)):
    if options is None:
        return None
    if not isinstance(options, dict):
        raise ValueError(f"options {_SHORT.repr(options)}: expected a dict (keys: {', '.join(allowed)})")
    unknown = sorted(set(map(str, options)) - set(allowed))
    if unknown:
        raise ValueError(f"options: unknown key `{unknown[0]}` (expected one of: {', '.join(allowed)})")
    x0 = options.get("x0")
    return None if x0 is None else _floats(x0, 'options["x0"]', expected)


class DoublePendulumEnv(gym.Env):
    """One acrobot or pendubot of the benchmark (``dpbench/Acrobot-v0``, ``dpbench/Pendubot-v0``).

    Observation: the measured state ``[q1, q2, dq1, dq2]`` (float64; the true state unless
    measurement noise or delay is on). Action: the torque (N·m) on the actuated joint, shape (1,).
    Keyword arguments: ``model``, ``dt``, ``integrator``, ``episode_steps``, ``torque_limit``,
    ``x0``, ``start_noise``, ``frictionless``, ``randomise``, ``resets``, ``reward`` and
    ``reward_fn`` (``docs/python.md``).
    """

    metadata = {"render_modes": []}

    def __init__(self, robot="pendubot", reward_fn=None, render_mode=None, **kwargs):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: the environment does not render")
        self._name = _NAMES.get(robot, robot)
        self._obs = np.zeros(4)
        self._core = _native.Env(robot, _options(kwargs), self._name, 0, self._obs)
        tl = self._core.torque_limit
        self.observation_space = spaces.Box(-np.inf, np.inf, (4,), np.float64)
        self.action_space = spaces.Box(-tl, tl, (1,), np.float64)
        self.dt = self._core.dt
        self.episode_steps = self._core.episode_steps
        self._reward_fn = reward_fn
        self._seeded = False

    def reset(self, *, seed=None, options=None):
        seed = _seed(seed)
        x0 = _x0(options, "4 numbers [q1, q2, dq1, dq2]")
        super().reset(seed=seed)
        if seed is not None:
            self._core.seed(seed)
        elif not self._seeded:
            self._core.seed(int(self.np_random.integers(2**63)))
        self._seeded = True
        if x0 is not None and x0.shape != (4,):
            raise ValueError(f"options[\"x0\"] of shape {x0.shape}: expected 4 numbers [q1, q2, dq1, dq2]")
        self._core.reset(None if x0 is None else x0.tolist())
        return self._obs.copy(), {}

    def step(self, action):
        expected = "shape (1,), the torque (N·m) on the actuated joint"
        if type(action) is np.ndarray and action.shape == (1,) and action.dtype == np.float64:
            u = action[0]
        else:
            a = _floats(action, "action", expected)
            if a.shape != (1,):
                raise ValueError(f"action of shape {a.shape}: expected {expected}")
            u = a[0]
        if self._reward_fn is None:
            reward, terminated, truncated = self._core.step(u)
            obs = self._obs.copy()
        else:
            before = self._obs.copy()
            _, terminated, truncated = self._core.step(u)
            obs = self._obs.copy()
            reward = float(self._reward_fn(before, np.asarray(action, dtype=np.float64), obs))
        info = {}
        if terminated:
            info["failure"] = self._core.failure()
        return obs, reward, terminated, truncated, info


class DoublePendulumVecEnv(VectorEnv):
    """``num_envs`` environments stepped in one call into Rust, in parallel over the cores, with
    next-step autoreset. Environment ``i`` is seeded ``seed + i``. With ``copy=False`` the arrays
    returned are the engine's own (overwritten by the next step)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs=1, robot="pendubot", reward_fn=None, copy=True, render_mode=None, **kwargs):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: the environment does not render")
        self._name = _NAMES.get(robot, robot)
        n = _integer(num_envs, "num_envs", 1, _native.MAX_ENVS)
        self._core = _native.VecEnv(robot, _options(kwargs), self._name, n, 0)
        self.num_envs = n
        self._actions = np.zeros(n)
        self._obs = np.zeros((n, 4))
        self._rewards = np.zeros(n)
        self._terminated = np.zeros(n, dtype=bool)
        self._truncated = np.zeros(n, dtype=bool)
        self._core.attach(self._actions, self._obs, self._rewards, self._terminated, self._truncated)
        tl = self._core.torque_limit
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (4,), np.float64)
        self.single_action_space = spaces.Box(-tl, tl, (1,), np.float64)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self.dt = self._core.dt
        self.episode_steps = self._core.episode_steps
        self.render_mode = None
        self._reward_fn = reward_fn
        self._copy = copy
        self._seeded = False

    def _out(self, a):
        return a.copy() if self._copy else a

    def reset(self, *, seed=None, options=None):
        if isinstance(seed, (list, tuple)):
            raise ValueError("seed: expected one integer (environment i is seeded seed + i)")
        seed = _seed(seed, self.num_envs)
        x0 = _x0(options, f"(4,) or ({self.num_envs}, 4) numbers")
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        elif not self._seeded:
            seed = int(self.np_random.integers(2**63))
        self._seeded = True
        if x0 is not None and x0.shape not in ((4,), (self.num_envs, 4)):
            raise ValueError(f"options[\"x0\"] of shape {x0.shape}: expected (4,) or ({self.num_envs}, 4)")
        self._core.reset(seed, None if x0 is None else x0.ravel().tolist())
        self._terminated[:] = False
        self._truncated[:] = False
        return self._out(self._obs), {}

    def step(self, actions):
        n = self.num_envs
        a = _floats(actions, "actions", f"shape ({n}, 1), one torque (N·m) per environment")
        if a.shape not in ((n, 1), (n,)):
            raise ValueError(f"actions of shape {a.shape}: expected ({n}, 1), one torque (N·m) per environment")
        np.copyto(self._actions, a.reshape(n))
        if self._reward_fn is not None:
            before, resetting = self._obs.copy(), self._terminated | self._truncated
        failures = self._core.step()
        obs, rewards = self._out(self._obs), self._out(self._rewards)
        if self._reward_fn is not None:
            rewards = np.asarray(self._reward_fn(before, a.reshape(n, 1), self._obs), dtype=np.float64).reshape(n)
            rewards[resetting] = 0.0  # an autoreset step earns nothing
        infos = {}
        if failures:
            failure = np.full(n, None, dtype=object)
            mask = np.zeros(n, dtype=bool)
            for i, why in failures:
                failure[i], mask[i] = why, True
            infos = {"failure": failure, "_failure": mask}
        return obs, rewards, self._out(self._terminated), self._out(self._truncated), infos
