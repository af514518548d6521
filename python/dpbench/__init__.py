"""dpbench in Python: the benchmark's main job as a function, its results as Arrow tables, and its
engine as Gymnasium environments (``docs/python.md``).

``import dpbench`` registers ``dpbench/Acrobot-v0`` and ``dpbench/Pendubot-v0``.
"""

import operator
import os

from ._native import MAX_ENVS, SHIPPED_MODELS, DpbenchError, RunResult, Table
from ._native import run as _run

__all__ = ["run", "RunResult", "Table", "DpbenchError", "MAX_ENVS", "SHIPPED_MODELS"]


def run(scenario, out=None, threads=0, only=(), resume=False, journal=True):
    """Run a scenario as ``dpbench run`` does and return its tables.

    ``scenario`` is a scenario file, ``out`` one folder for results and report (default
    ``results/<scenario>/`` and ``report/<scenario>/``), ``threads`` the worker threads (0: all
    cores), ``only`` filters such as ``["controller=lqr", "robot=pendubot"]``. Progress and the
    summary go to stderr. The result's ``runs``, ``scores``, ``traces`` and ``timings`` are Arrow
    tables (``pyarrow.table(r.runs)``, ``polars.DataFrame(r.runs)``, no copy). Errors raise
    ``DpbenchError`` with the CLI's message; Ctrl-C raises ``KeyboardInterrupt`` and writes no table.
    """
    if isinstance(only, str):
        only = [only]
    try:
        threads = None if isinstance(threads, bool) else operator.index(threads)
    except TypeError:
        threads = None
    if threads is None or not 0 <= threads < 2**32:
        raise ValueError("threads: expected an integer in 0..2**32 (0: all cores)")
    for name, flag in (("resume", resume), ("journal", journal)):
        if not isinstance(flag, bool):
            raise ValueError(f"{name} = {flag!r:.40}: expected True or False")
    try:
        only = [str(o) for o in only]
    except TypeError:
        raise ValueError(f"only = {only!r:.40}: expected a filter string or a list of them") from None
    return _run(_path(scenario, "scenario"), None if out is None else _path(out, "out"), threads, only, resume, journal)


def _path(value, name):
    try:
        return os.fspath(value)
    except TypeError:
        raise ValueError(f"{name} = {value!r:.40}: expected a path (str or os.PathLike)") from None


def _register():
    try:
        import gymnasium
    except ImportError:  # the environments need gymnasium; dpbench.run does not
        return
    for name, robot in (("Acrobot", "acrobot"), ("Pendubot", "pendubot")):
        env_id = f"dpbench/{name}-v0"
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="dpbench.envs:DoublePendulumEnv",
            vector_entry_point="dpbench.envs:DoublePendulumVecEnv",
            kwargs={"robot": robot},
        )


_register()
