"""The Python API under mutation fuzzing (``fuzz_api.py``; ``docs/robustness-of-inputs.md``, kind
``python_api``): ``DPBENCH_FUZZ_CASES`` (default 1000) seeded cases from ``DPBENCH_FUZZ_SEED`` (default 0)
in a child process under a 3-GiB address-space limit; a case that panics, raises an undocumented
error, crashes the process or runs longer than ``DPBENCH_FUZZ_TIMEOUT_S`` (30) fails the test with
the seed that reproduces it."""

import json
import os
import pathlib
import resource
import select
import subprocess
import sys
import tempfile
import time

import pytest

pytest.importorskip("gymnasium")

DRIVER = pathlib.Path(__file__).with_name("fuzz_api.py")
MEMORY = 3 << 30


def limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def run_from(first, last, timeout):
    """Run cases first..last in one child; returns (verdicts, the seed the child died or hung in, why)."""
    with tempfile.TemporaryFile("w+") as err:
        child = subprocess.Popen(
            [sys.executable, str(DRIVER), str(first), str(last - first)],
            stdout=subprocess.PIPE,
            stderr=err,
            preexec_fn=limit_memory,
            text=True,
        )
        verdicts, current = {}, first
        deadline = time.monotonic() + timeout
        while True:
            ready, _, _ = select.select([child.stdout], [], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                child.kill()
                child.wait()
                return verdicts, current, f"no reply within {timeout} s"
            line = child.stdout.readline()
            if not line:
                break
            if line.startswith("start "):
                current, deadline = int(line.split()[1]), time.monotonic() + timeout
            elif line.startswith("done "):
                d = json.loads(line[5:])
                verdicts[d["seed"]] = (d["verdict"], d["what"])
                current = d["seed"] + 1
        code = child.wait()
        err.seek(0)
        tail = err.read()[-600:]
    if current < last:
        return verdicts, current, f"the process ended with {code} before the case's end: {tail}"
    assert code == 0, f"fuzz driver exited {code}: {tail}"
    return verdicts, None, ""


def test_python_api():
    first = int(os.environ.get("DPBENCH_FUZZ_SEED", "0"))
    cases = int(os.environ.get("DPBENCH_FUZZ_CASES", "1000"))
    timeout = float(os.environ.get("DPBENCH_FUZZ_TIMEOUT_S", "30"))
    verdicts, seed = {}, first
    while seed < first + cases:
        got, died, why = run_from(seed, first + cases, timeout)
        verdicts.update(got)
        if died is None:
            break
        verdicts[died] = (f"failure: {why}", ["(the case's calls: replay it)"])
        seed = died + 1
    tally = {}
    for verdict, _ in verdicts.values():
        key = "failure" if verdict.startswith("failure") else verdict
        tally[key] = tally.get(key, 0) + 1
    print(f"python_api: {cases} cases from seed {first}: {tally}")
    failures = [
        f"seed {s}: {v}\n  {'; '.join(w)}\n  replay: DPBENCH_FUZZ_SEED={s} DPBENCH_FUZZ_CASES=1 pytest {__file__}"
        for s, (v, w) in sorted(verdicts.items())
        if v.startswith("failure")
    ]
    assert not failures, f"{len(failures)} of {cases} cases failed:\n" + "\n".join(failures[:20])
    assert len(verdicts) == cases
    # the cases reach both sides of the contract: calls that succeed and errors that name the input
    if cases >= 50:
        assert tally.get("accepted", 0) > cases // 10 and tally.get("rejected", 0) > cases // 10, tally
