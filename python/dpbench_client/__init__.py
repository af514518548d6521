"""dpbench_client: serve a double-pendulum controller to dpbench over its external-controller protocol
(docs/controller-protocol.md, versions 1 and 2; docs/python.md)."""

from .server import ProtocolError, serve, serve_batch

__all__ = ["serve", "serve_batch", "ProtocolError"]
__version__ = "0.1.0"
