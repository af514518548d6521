"""dpbench_client: serve a double-pendulum controller to dpbench over its external-controller protocol
(docs/controller-protocol.md, versions 1 and 2; docs/python.md)."""

from .server import ProtocolError, serve, serve_batch

__all__ = ["serve", "serve_batch", "ProtocolError", "__version__"]

try:  # the one version is the distribution's (python/Cargo.toml, through maturin)
    from importlib.metadata import PackageNotFoundError, version

    __version__ = version("dpbench-harness")
except PackageNotFoundError:  # used from the source tree (PYTHONPATH), not installed
    __version__ = "unknown"
