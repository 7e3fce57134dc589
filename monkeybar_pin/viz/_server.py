"""The MeshCat server process of :class:`~monkeybar_pin.viz.viewer.TrajectoryViewer`.

``python -m monkeybar_pin.viz._server --host H --port P --parent PID`` runs meshcat's
``ZMQWebSocketBridge`` with two differences from ``meshcat.servers.zmqserver``: the
web page is served on ``H`` only (meshcat's own server listens on every interface
whatever it prints), and the process ends by itself once ``PID`` has gone (a
viewer killed without the chance to stop its server leaves nothing behind). The
ZeroMQ command socket always binds to loopback. The first two lines printed are
``zmq_url=...`` and ``web_url=...``, as meshcat's server prints them.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Sequence

PARENT_POLL = 0.5  #: Period of the check that the parent process is alive [s].
LOOPBACK = "127.0.0.1"


def main(argv: Sequence[str] | None = None) -> None:
    """Serve until SIGTERM, SIGINT, SIGHUP or the end of the parent process."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--host", default=LOOPBACK)
    parser.add_argument("--port", type=int, default=None)
    parser.add_argument("--parent", type=int, default=None)
    args = parser.parse_args(argv)

    import tornado.ioloop
    from meshcat.servers import zmqserver

    class Bridge(zmqserver.ZMQWebSocketBridge):  # type: ignore[misc]
        """meshcat's bridge with its web server bound to ``args.host`` alone."""

        def make_app(self) -> object:
            app = super().make_app()
            listen = app.listen

            def listen_on_host(port: int, **kwargs: object) -> object:
                return listen(port, address=args.host, **kwargs)

            app.listen = listen_on_host
            return app

    # the command socket stays on loopback; the page is served on --host
    bridge = Bridge(host=LOOPBACK, port=args.port)
    web_url = bridge.web_url.replace(f"//{LOOPBACK}:", f"//{args.host}:", 1)
    bridge.web_url = web_url
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={web_url}", flush=True)
    loop = tornado.ioloop.IOLoop.current()

    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        loop.asyncio_loop.add_signal_handler(sig, loop.stop)  # type: ignore[attr-defined]
    if args.parent is not None:
        parent = args.parent

        def check_parent() -> None:
            if os.getppid() != parent:
                loop.stop()

        tornado.ioloop.PeriodicCallback(check_parent, 1e3 * PARENT_POLL).start()
    loop.start()
    sys.stdout.flush()


if __name__ == "__main__":
    main()
