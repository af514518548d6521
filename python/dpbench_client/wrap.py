"""python -m dpbench_client.wrap FILE.py:NAME (or `dpbench-wrap FILE.py:NAME`) — serve an existing reference-style controller file as is.

The file is imported (its folder first on sys.path), `NAME` taken from it, and every run gets its own
`copy.deepcopy` of that object as loaded, then `reset()` and `init()` on the copy (as the reference's
benchmark does before every simulation), then `get_control_output(x, t)` per step.

An object that cannot be deep-copied (the copy raises, e.g. RecursionError from a class whose
`__getattr__` recurses on a half-built copy) is said once on stderr; then the first run gets the object
as loaded (never used before) and every later run a fresh import of the file: the file's code runs
again, so its cost is the file's own load time per run.

A file that raises while being imported, or has no `NAME`, is served anyway: every reset is answered
with the error's last line, so each run fails with it as its reason.
"""

from __future__ import annotations

import copy
import importlib.util
import os
import sys
import traceback
from typing import Any, Optional, Sequence, Tuple

from . import _wire
from .server import serve


def parse(target: str) -> Tuple[str, str]:
    """(absolute FILE.py, NAME) for `target` = "FILE.py:NAME"."""
    path, sep, name = target.rpartition(":")
    if not sep or not path or not name:
        raise SystemExit("usage: python -m dpbench_client.wrap FILE.py:NAME")
    return os.path.abspath(path), name


def import_object(path: str, name: str) -> Any:
    """Run the file `path` as a fresh module and return its `name`."""
    spec = importlib.util.spec_from_file_location(os.path.splitext(os.path.basename(path))[0], path)
    if spec is None or spec.loader is None:
        raise ImportError("cannot import %s" % path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    try:
        return getattr(module, name)
    except AttributeError:
        raise AttributeError("%s has no `%s`" % (path, name)) from None


class Fresh:
    """The factory of every run's controller: a deep copy of `original` (the object NAME of `path` as
    loaded); once a deep copy has failed, `original` itself for the first run that asks and a fresh import
    of the file for every later one."""

    def __init__(self, original: Any, path: str, name: str) -> None:
        self.original, self.path, self.name = original, path, name
        self.copy_failed = False
        self.original_given = False

    def __call__(self) -> Any:
        if not self.copy_failed:
            try:
                return copy.deepcopy(self.original)
            except Exception as e:  # RecursionError included; the original is left as loaded
                self.copy_failed = True
                _wire.log(
                    "`%s` of %s cannot be deep-copied (%s): each run gets a fresh import of the file instead"
                    % (self.name, self.path, _wire.last_line(e)))
        if not self.original_given:
            self.original_given = True
            return self.original
        return import_object(self.path, self.name)


class Failed:
    """The factory of a file that could not be loaded: raises its import's exception for every run."""

    def __init__(self, error: BaseException) -> None:
        self.error = error

    def __call__(self) -> Any:
        raise self.error.with_traceback(None)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Serve `argv[1]` (default: the command line's) = "FILE.py:NAME"; returns the exit code. The
    console script `dpbench-wrap` calls it without arguments."""
    if argv is None:
        argv = sys.argv
    if len(argv) != 2:
        sys.stderr.write("usage: python -m dpbench_client.wrap FILE.py:NAME\n")
        return 2
    path, name = parse(argv[1])
    # stdout carries the protocol: anything the module prints while loading goes to stderr
    real, sys.stdout = sys.stdout, sys.stderr
    try:
        sys.path.insert(0, os.path.dirname(path))
        factory: Any = Fresh(import_object(path, name), path, name)
    except Exception as e:  # the entry's own import failed: its runs fail with the reason, dpbench goes on
        traceback.print_exc(file=sys.stderr)
        factory = Failed(e)
    finally:
        sys.stdout = real
    return serve(factory)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
