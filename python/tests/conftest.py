"""Shared helpers of the Python package's tests (run against the installed package: `.ci/run`)."""

import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture
def repo():
    return REPO


@pytest.fixture
def dpbench_bin():
    """The CLI binary (`DPBENCH_BIN`, else target/release/dpbench); missing fails under CI, else skips."""
    path = pathlib.Path(os.environ.get("DPBENCH_BIN", REPO / "target" / "release" / "dpbench"))
    if not path.is_file():
        if os.environ.get("CI"):
            pytest.fail(f"{path}: the dpbench binary is missing (build it with `cargo build --release`)")
        pytest.skip(f"{path}: no dpbench binary")
    return path
