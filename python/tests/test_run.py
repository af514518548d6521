"""dpbench.run: the CLI's job as a function, its tables as Arrow (no copy), its errors, Ctrl-C."""

import os
import signal
import subprocess
import threading
import time

import numpy as np
import pyarrow as pa
import pytest

import dpbench

ONLY = ["controller=lqr", "robot=pendubot"]


def address(table, column):
    """The address of a column's value buffer (first chunk) after import through pyarrow."""
    return pa.table(table).column(column).chunk(0).buffers()[1].address


def test_run_returns_the_tables_as_arrow_without_a_copy(tmp_path, repo):
    r = dpbench.run(repo / "scenarios" / "smoke.toml", out=tmp_path, threads=2, only=ONLY)
    runs = pa.table(r.runs)
    assert runs.num_rows == len(r.runs) > 0
    assert set(runs.column("controller").to_pylist()) == {"lqr"}
    assert set(runs.column("robot").to_pylist()) == {"pendubot"}
    # the same rows as the Parquet file the job wrote
    import pyarrow.parquet as pq

    on_disk = pq.read_table(tmp_path / "runs.parquet")
    assert np.array_equal(on_disk.column("value").to_numpy(), runs.column("value").to_numpy(), equal_nan=True)
    assert on_disk.column("success").to_pylist() == runs.column("success").to_pylist()
    scores = pa.table(r.scores)
    assert scores.num_rows > 0 and "controller" in scores.column_names
    assert pa.table(r.traces).num_rows > 0 and pa.table(r.timings).num_rows == runs.num_rows
    # every export hands over the Rust buffers themselves: the same address each time, never a copy
    assert address(r.runs, "value") == address(r.runs, "value")
    assert (tmp_path / "scores.parquet").is_file() and (tmp_path / "leaderboard.md").is_file()


def test_polars_and_pandas_read_the_tables_without_a_copy(tmp_path, repo):
    r = dpbench.run(repo / "scenarios" / "smoke.toml", out=tmp_path, only=ONLY)
    want = address(r.runs, "value")
    try:
        import polars as pl
    except ImportError:
        pl = None
    if pl is not None:
        df = pl.DataFrame(r.runs)
        assert df.height == len(r.runs)
        # polars holds the same buffer: its own Arrow export (zero-copy) points at it
        assert df["value"].to_arrow().buffers()[1].address == want, "polars imported the same buffer"
    try:
        import pandas as pd
    except ImportError:
        pd = None
    if pd is not None:
        frame = pa.table(r.runs).to_pandas(types_mapper=pd.ArrowDtype)
        assert len(frame) == len(r.runs)
        assert frame["value"].array._pa_array.chunk(0).buffers()[1].address == want
    if pl is None and pd is None:
        pytest.skip("neither polars nor pandas installed")


def test_errors_carry_the_clis_message(tmp_path, repo, dpbench_bin):
    missing = tmp_path / "missing.toml"
    with pytest.raises(dpbench.DpbenchError) as e:
        dpbench.run(missing, out=tmp_path / "o")
    cli = subprocess.run([dpbench_bin, "run", missing, "--out", tmp_path / "o"], capture_output=True, text=True)
    assert cli.returncode != 0 and str(e.value) in cli.stderr, (str(e.value), cli.stderr)
    bad = tmp_path / "bad.toml"
    bad.write_text((repo / "scenarios" / "smoke.toml").read_text().replace("[[robots]]", "bogus = 1\n[[robots]]", 1))
    with pytest.raises(dpbench.DpbenchError, match="bogus"):
        dpbench.run(bad, out=tmp_path / "o")
    with pytest.raises(ValueError, match="expected robot, controller or criterion"):
        dpbench.run(repo / "scenarios" / "smoke.toml", only=["colour=red"])
    with pytest.raises(dpbench.DpbenchError, match="no run matches the --only filters"):
        dpbench.run(repo / "scenarios" / "smoke.toml", out=tmp_path / "o", only=["controller=nobody"])


def test_ctrl_c_raises_keyboard_interrupt_and_writes_no_table(tmp_path, repo, capfd):
    out = tmp_path / "out"
    # signal the main thread once the sweep is under way (its journal has grown past its header: a run is
    # recorded), not after a fixed delay, which a loaded machine may overrun. SAC+LQR on both robots on one
    # thread takes seconds, far longer than the watcher's 5-ms polls and the binding's 100-ms signal checks.
    only = ["controller=sac_lqr"]
    journal = out / "run.journal"

    def size() -> int:
        return journal.stat().st_size if journal.exists() else -1

    def interrupt_once_started() -> None:
        deadline = time.monotonic() + 30
        while size() < 0 and time.monotonic() < deadline:
            time.sleep(0.005)
        header = size()
        while size() <= header and time.monotonic() < deadline:
            time.sleep(0.005)
        os.kill(os.getpid(), signal.SIGINT)

    # Ctrl-C's handler, whatever the process inherited: a shell starts a background job (`cmd &`) with SIGINT
    # ignored, and Python then installs no handler of its own
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        watcher = threading.Thread(target=interrupt_once_started)
        watcher.start()
        start = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            dpbench.run(repo / "scenarios" / "robustness.toml", out=out, threads=1, only=only)
        assert time.monotonic() - start < 30
        watcher.join()
    finally:
        signal.signal(signal.SIGINT, previous)
    written = sorted(p.name for p in out.iterdir()) if out.exists() else []
    assert not [n for n in written if n.endswith(".parquet") or ".tmp" in n], written
    # the finished runs are journaled: the run resumes from them
    assert "run.journal" in written
    capfd.readouterr()
    r = dpbench.run(repo / "scenarios" / "robustness.toml", out=out, only=only, resume=True)
    assert len(r.runs) > 0 and (out / "runs.parquet").is_file() and not (out / "run.journal").exists()
    err = capfd.readouterr().err
    assert "resume: " in err and "runs recorded in the journal" in err, err
