"""meshcat's zmq + web server bound to 127.0.0.1 only (meshcat 0.3's own binds its web port
on every interface): `python -m teleop.view.meshcat_server` prints `zmq_url=...` and
`web_url=...` like `python -m meshcat.servers.zmqserver`, then serves until killed."""

from __future__ import annotations

import sys

__all__ = ["LOOPBACK", "main"]

LOOPBACK = "127.0.0.1"


def main() -> int:
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        def make_app(self):  # type: ignore[no-untyped-def]
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kw: listen(port, address=LOOPBACK, **kw)
            return app

    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
