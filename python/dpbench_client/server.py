"""serve(factory) and serve_batch(policy): a submission's main loop over dpbench's protocol, versions 1
and 2 (docs/controller-protocol.md, docs/python.md)."""

from __future__ import annotations

import inspect
import json
import os
import sys
import traceback
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Set, Tuple

from . import _wire
from ._wire import np

# What a factory or policy hook may ask for by naming a parameter (or get all of with **kwargs).
RESET_FIELDS: Tuple[str, ...] = ("seed", "robot", "model", "dt", "t0", "t_final", "torque_limit", "x0", "id")


class ProtocolError(Exception):
    """A message dpbench should not have sent (or a reply that cannot be made)."""


def _accepts(fn: Callable[..., Any], names: Iterable[str]) -> Set[str]:
    """The subset of `names` that `fn` takes as keyword arguments (all of them if it takes **kwargs)."""
    wanted = set(names)
    try:
        params = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):
        return set()
    if any(p.kind == p.VAR_KEYWORD for p in params):
        return wanted
    return {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)} & wanted


def _runs(msg: Mapping[str, Any]) -> List[Dict[str, Any]]:
    """A reset's runs as [{"id", "seed", "x0"}] whatever its protocol."""
    if msg.get("protocol") == 1:
        return [{"id": 0, "seed": msg.get("seed"), "x0": msg.get("x0")}]
    runs = msg.get("runs")
    if not isinstance(runs, list):
        raise ProtocolError("reset without `runs`")
    return runs


def _pair(u: Any) -> Tuple[float, float]:
    try:
        a, b = u
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        raise TypeError("get_control_output returned %s, not two torques" % _show(u)) from None
    return a, b


def _show(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:60] + "..."


class _PerRun:
    """serve(factory): one controller object per run."""

    def __init__(self, factory: Callable[..., Any]) -> None:
        self.factory = factory
        self.wants = _accepts(factory, RESET_FIELDS)
        self.objs: Dict[int, Any] = {}

    def reset(self, msg: Mapping[str, Any]) -> None:
        self.objs = {}
        for run in _runs(msg):
            info = dict(msg, **run)
            obj = self.factory(**{k: info.get(k) for k in self.wants})
            if "seed" not in self.wants and callable(getattr(obj, "set_seed", None)):
                obj.set_seed(info.get("seed"))
            for hook in ("reset", "init"):  # as the reference's benchmark does before every simulation
                f = getattr(obj, hook, None)
                if callable(f):
                    f()
            self.objs[int(run["id"])] = obj

    def control(self, obj: Any, t: float, x: Any, after_reset: bool) -> Tuple[float, float]:
        if after_reset:
            f = getattr(obj, "after_reset", None)
            if callable(f):
                f()
        if np is not None:
            x = np.array(x, dtype=float)
        return _pair(obj.get_control_output(x, t))

    def step1(self, t: float, x: Sequence[float], after_reset: bool) -> Tuple[float, float]:
        return self.control(self.objs[0], t, x, after_reset)

    def step2(self, t: float, ids: Sequence[int], X: Any, after: Sequence[bool]) -> Tuple[Any, Dict[int, str]]:
        U: List[Tuple[float, float]] = []
        errors: Dict[int, str] = {}
        for j, i in enumerate(ids):
            i = int(i)
            obj = self.objs.get(i)
            try:
                if obj is None:
                    raise ProtocolError("step for run %d, which is not in the batch" % i)
                U.append(self.control(obj, t, X[j], bool(after[j])))
            except Exception as e:  # this run fails; the others go on
                traceback.print_exc(file=sys.stderr)
                errors[i] = _wire.last_line(e)
                self.objs.pop(i, None)
                U.append((0.0, 0.0))
        return U, errors


class _Batch:
    """serve_batch(policy): one vectorised call per step."""

    def __init__(self, policy: Callable[..., Any], on_reset: Optional[Callable[[Dict[str, Any]], Any]]) -> None:
        self.policy = policy
        self.on_reset = on_reset
        self.wants = _accepts(policy, ("ids", "after_reset"))

    def reset(self, msg: Mapping[str, Any]) -> None:
        msg = dict(msg, runs=_runs(msg))
        if self.on_reset is not None:
            self.on_reset(msg)

    def call(self, t: float, ids: Any, X: Any, after: Any) -> Any:
        kw: Dict[str, Any] = {}
        if "ids" in self.wants:
            kw["ids"] = ids
        if "after_reset" in self.wants:
            kw["after_reset"] = after
        n = len(ids)
        U = self.policy(t, X, **kw)
        if np is not None:
            U = np.asarray(U, dtype=float)
            if U.shape != (n, 2):
                raise ValueError("the policy returned an array of shape %s for %d runs, not (%d, 2)" % (U.shape, n, n))
            return U
        U = [_pair(u) for u in U]
        if len(U) != n:
            raise ValueError("the policy returned %d torque pairs for %d runs" % (len(U), n))
        return U

    def step1(self, t: float, x: Sequence[float], after_reset: bool) -> Tuple[float, float]:
        ids: Any = [0]
        after: Any = [after_reset]
        X: Any
        if np is not None:
            ids, after = np.zeros(1, dtype=np.uint32), np.array([after_reset])
            X = np.array([x], dtype=float)
        else:
            X = [list(x)]
        U = self.call(t, ids, X, after)
        return float(U[0][0]), float(U[0][1])

    def step2(self, t: float, ids: Any, X: Any, after: Any) -> Tuple[Any, Dict[int, str]]:
        if np is not None and not isinstance(X, np.ndarray):
            ids, after = np.asarray(ids, dtype=np.uint32), np.asarray(after, dtype=bool)
            X = np.asarray(X, dtype=float).reshape(len(ids), 4)
        return self.call(t, ids, X, after), {}


def _loop(handler: Any, framing: str) -> int:
    wire = _wire.Wire()
    protocol: Optional[int] = None
    binary = False
    match = _wire.STEP1.fullmatch
    said: Optional[str] = None  # what the log last said about protocol and framing
    while True:
        first = wire.peek()
        if not first:
            return 0  # dpbench closed stdin: no more runs
        try:
            if binary and first == b"D":
                t, ids, after, X = wire.read_frame()
                U, errors = handler.step2(t, ids, X, after)
                wire.write(_wire.torques2(ids, U, errors, True))
                continue
            line = wire.readline()
            m = match(line) if protocol == 1 else None
            if m is not None:
                x = [float(m[2]), float(m[3]), float(m[4]), float(m[5])]
                wire.write(_wire.torque1(*handler.step1(float(m[1]), x, False)))
                continue
            try:
                msg = json.loads(line)
            except ValueError as e:
                raise ProtocolError("not a JSON line (%s): %r" % (e, line[:80])) from None
            if not isinstance(msg, dict):
                raise ProtocolError("not a JSON object: %r" % line[:80])
            kind = msg.get("type")
            if kind == "reset":
                protocol, binary = None, False
                p = msg.get("protocol")
                if p not in (1, 2) or isinstance(p, bool):
                    raise ProtocolError("reset speaks protocol %r; dpbench_client speaks 1 and 2" % (p,))
                handler.reset(msg)
                protocol = p
                if p == 2:
                    binary = framing == "binary" and "binary" in (msg.get("framings") or [])
                    wire.write(_wire.ready(2, "binary" if binary else "json"))
                else:
                    wire.write(_wire.ready(1))
                how = "protocol %d, %s framing, %s" % (
                    p, "binary" if binary else "JSON", "numpy %s" % np.__version__ if np is not None else "no numpy")
                if how != said:
                    _wire.log(how)
                    said = how
            elif kind == "step" and protocol == 1:
                x = msg.get("x")
                wire.write(_wire.torque1(*handler.step1(msg.get("t"), x, bool(msg.get("after_reset")))))
            elif kind == "step" and protocol == 2:
                ids = msg.get("ids")
                marked = set(msg.get("after_reset") or [])
                after = [i in marked for i in ids]
                U, errors = handler.step2(msg.get("t"), ids, msg.get("x"), after)
                wire.write(_wire.torques2(ids, U, errors, False))
            elif kind == "step":
                raise ProtocolError("step before a successful reset")
            else:
                raise ProtocolError("unknown message type %r" % (kind,))
        except (BrokenPipeError, KeyboardInterrupt):
            raise
        except Exception as e:  # the user's code, a bad return value or a protocol problem
            traceback.print_exc(file=sys.stderr)
            if isinstance(e, ProtocolError):
                protocol = None  # no more steps until the next reset
            wire.write(_wire.error(_wire.last_line(e)))


def _main(handler: Any, framing: str) -> int:
    framing = os.environ.get("DPBENCH_CLIENT_FRAMING", framing)
    if framing not in ("binary", "json"):
        raise ValueError("framing must be 'binary' or 'json', not %r" % (framing,))
    try:
        return _loop(handler, framing)
    except BrokenPipeError:
        _wire.log("stdout closed by dpbench")
        return 0
    except KeyboardInterrupt:
        return 130


def serve(factory: Callable[..., Any], framing: str = "binary") -> int:
    """Serve dpbench's protocol (1 or 2, as each reset says) until the end of input, with one controller
    object per run: `factory(...)` gets, by name, the reset fields its parameters ask for (`seed`, `robot`,
    `model`, `dt`, `t0`, `t_final`, `torque_limit`, `x0`, `id`); if it does not take `seed` and the object
    has `set_seed`, that is called with the run's seed. Then `reset()` and `init()`, where present. Each
    step calls `get_control_output(x, t)` (x a numpy array when numpy is installed), after `after_reset()`
    on the first step after a reset of simulation v3. Returns the exit code."""
    return _main(_PerRun(factory), framing)


def serve_batch(
    policy: Callable[..., Any],
    on_reset: Optional[Callable[[Dict[str, Any]], Any]] = None,
    framing: str = "binary",
) -> int:
    """Serve a vectorised `policy(t, X) -> U` (X: n x 4 measured states, U: n x 2 torques; numpy arrays
    when numpy is installed). If the policy takes `ids` or `after_reset` parameters it gets the runs' ids
    and a mask of the runs at their first step after a reset of simulation v3. `on_reset(msg)` is called
    with each reset message (its `runs` list holds every run's id, seed and x0). Returns the exit code."""
    return _main(_Batch(policy, on_reset), framing)
