"""python -m dpbench_client.wrap FILE.py:NAME — serve an existing reference-style controller file as is.

The file is imported (its folder first on sys.path), `NAME` taken from it, and every run gets its own
`copy.deepcopy` of that object as loaded, then `reset()` and `init()` on the copy (as the reference's
benchmark does before every simulation), then `get_control_output(x, t)` per step.
"""

import copy
import importlib.util
import os
import sys

from .server import serve


def load(target):
    """The object NAME of FILE.py, for `target` = "FILE.py:NAME"."""
    path, sep, name = target.rpartition(":")
    if not sep or not path or not name:
        raise SystemExit("usage: python -m dpbench_client.wrap FILE.py:NAME")
    path = os.path.abspath(path)
    sys.path.insert(0, os.path.dirname(path))
    spec = importlib.util.spec_from_file_location(os.path.splitext(os.path.basename(path))[0], path)
    if spec is None or spec.loader is None:
        raise SystemExit("cannot import %s" % path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    try:
        return getattr(module, name)
    except AttributeError:
        raise SystemExit("%s has no `%s`" % (path, name)) from None


def main(argv):
    if len(argv) != 2:
        sys.stderr.write("usage: python -m dpbench_client.wrap FILE.py:NAME\n")
        return 2
    # stdout carries the protocol: anything the module prints while loading goes to stderr
    real, sys.stdout = sys.stdout, sys.stderr
    try:
        original = load(argv[1])
    finally:
        sys.stdout = real
    return serve(lambda: copy.deepcopy(original))


if __name__ == "__main__":
    sys.exit(main(sys.argv))
