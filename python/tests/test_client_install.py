"""The installed client: the console script `dpbench-wrap` runs `python -m dpbench_client.wrap`, and
`dpbench_client.__version__` is the distribution's version (its one source, python/Cargo.toml)."""

import importlib.metadata
import os
import shutil
import subprocess
import sys

import dpbench_client


def test_dpbench_wrap_is_the_wrap_module():
    exe = shutil.which("dpbench-wrap") or os.path.join(os.path.dirname(sys.executable), "dpbench-wrap")
    assert os.path.isfile(exe), "the console script is installed beside the interpreter"
    r = subprocess.run([exe], stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r
    assert "usage: python -m dpbench_client.wrap FILE.py:NAME" in r.stderr


def test_version_is_the_distributions():
    installed = importlib.metadata.version("dpbench-harness")
    assert dpbench_client.__version__ == installed
    assert installed.count(".") == 2, installed
