"""The live viewer's meshcat server, listening on 127.0.0.1 only (or on the host asked for).

meshcat 0.3.2's own server (``meshcat.Visualizer()`` / ``meshcat-server``) binds its ZMQ
socket to 127.0.0.1 but its web server (tornado's ``app.listen(port)``) to *every*
interface (the unspecified IPv4 and IPv6 addresses), and it has no option to change that. This module runs
meshcat's bridge (:class:`meshcat.servers.zmqserver.ZMQWebSocketBridge`) in a process of
its own with the web server bound to ``host`` (default 127.0.0.1) and the ZMQ socket,
which only this package talks to, always on 127.0.0.1.

The server process ends with its owner: :meth:`ViewerServer.stop` (also run at exit), and
the server itself stops within half a second once the process that started it is gone
(even after SIGKILL), so no server outlives a ``compliant-hand teleop`` or ``replay``.

``python -m compliant_hand.viz.server --host HOST --parent PID`` is the server process
(it prints ``zmq_url=...`` and ``web_url=...``, then serves).
"""

from __future__ import annotations

import argparse
import atexit
import ipaddress
import os
import queue
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from compliant_hand.exceptions import CompliantHandError

#: Where the viewer listens unless told otherwise.
LOOPBACK = "127.0.0.1"
#: Seconds to wait for the server process to report its URLs.
START_TIMEOUT_S = 30.0
#: How often the server checks that its parent is still there [s].
PARENT_POLL_S = 0.5


def is_loopback(host: str) -> bool:
    """Whether ``host`` is reachable from this machine only (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def network_warning(host: str) -> str | None:
    """The warning printed when the viewer listens on ``host`` (None for a loopback address)."""
    if is_loopback(host):
        return None
    try:
        everywhere = not host or ipaddress.ip_address(host.strip("[]")).is_unspecified
    except ValueError:  # a host name
        everywhere = False
    where = "every network interface" if everywhere else host
    return (
        f"warning: the viewer listens on {where}: anyone who can reach this machine can open it "
        "and see the scene; use the default 127.0.0.1 unless you mean it"
    )


class ViewerServer:
    """A running server process (:meth:`start`), with its ``zmq_url`` and ``web_url``."""

    def __init__(self, proc: subprocess.Popen, zmq_url: str, web_url: str, host: str, log):
        self.proc, self.zmq_url, self.web_url, self.host = proc, zmq_url, web_url, host
        self._log = log
        atexit.register(self.stop)

    @property
    def pid(self) -> int:
        """The server process id."""
        return self.proc.pid

    @property
    def port(self) -> int:
        """The web server's TCP port."""
        return int(self.web_url.split("://", 1)[1].split("/", 1)[0].rsplit(":", 1)[1])

    @classmethod
    def start(cls, host: str = LOOPBACK, *, timeout: float = START_TIMEOUT_S) -> ViewerServer:
        """Start the server process with its web server on ``host``; wait for its URLs."""
        import compliant_hand

        root = str(Path(compliant_hand.__file__).resolve().parents[1])
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
        log = tempfile.TemporaryFile()  # the server's stderr (meshcat logs every browser connection)
        args = [sys.executable, "-u", "-m", "compliant_hand.viz.server", "--host", host]
        proc = subprocess.Popen(
            [*args, "--parent", str(os.getpid())],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=log,
            env=env,
            start_new_session=True,  # Ctrl-C in the terminal reaches the owner, which stops it
        )
        lines: queue.Queue[str | None] = queue.Queue()

        def read() -> None:
            assert proc.stdout is not None
            for raw in proc.stdout:
                lines.put(raw.decode("utf-8", "replace").strip())
            lines.put(None)

        threading.Thread(target=read, name="meshcat-server-stdout", daemon=True).start()
        urls: dict[str, str] = {}
        deadline = time.monotonic() + timeout
        while len(urls) < 2:
            try:
                line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                line = None
            if line is None:
                proc.kill()
                proc.wait()
                log.seek(0)
                tail = [t for t in log.read().decode("utf-8", "replace").splitlines() if t.strip()]
                log.close()
                why = tail[-1] if tail else f"no URL within {timeout:.0f} s"
                raise CompliantHandError(f"the meshcat server did not start: {why}")
            key, _, value = line.partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
        return cls(proc, urls["zmq_url"], urls["web_url"], host, log)

    def running(self) -> bool:
        """Whether the server process is still alive."""
        return self.proc.poll() is None

    def stop(self, timeout: float = 5.0) -> None:
        """End the server process (SIGTERM, then SIGKILL after ``timeout`` s); idempotent."""
        atexit.unregister(self.stop)
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self.proc.stdout is not None:
            self.proc.stdout.close()
        self._log.close()


def start_server(host: str = LOOPBACK):
    """Start the viewer server on ``host``, print its URL, and return a :class:`meshcat.Visualizer`.

    The visualizer's window is a :class:`~meshcat.visualizer.ViewerWindow` talking to the
    server; ``vis.window.server`` is the :class:`ViewerServer`, ``vis.window.close()``
    stops it (so does the end of the process).
    """
    import meshcat
    from meshcat.visualizer import ViewerWindow

    class ServerWindow(ViewerWindow):
        """meshcat's window, connected to a :class:`ViewerServer` this process owns."""

        def __init__(self, server: ViewerServer):  # no super(): meshcat's would start its own server
            self.server = server
            self.server_proc = server.proc
            self.zmq_url, self.web_url = server.zmq_url, server.web_url
            self.connect_zmq()

        def close(self) -> None:
            self.zmq_socket.close(linger=0)
            self.server.stop()

    server = ViewerServer.start(host)
    warning = network_warning(host)
    if warning:
        print(warning, file=sys.stderr, flush=True)
    print(f"meshcat viewer: {server.web_url}", flush=True)
    return meshcat.Visualizer(window=ServerWindow(server))


# ---------------------------------------------------------------------------- the server process
def serve(host: str, parent: int | None = None) -> None:
    """Run meshcat's bridge with the web server on ``host`` and ZMQ on 127.0.0.1 (blocks)."""
    import tornado.ioloop
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class Bridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kw: listen(port, address=host, **kw)  # meshcat: every interface
            return app

        def setup_zmq(self, url):
            return super().setup_zmq(f"tcp://{LOOPBACK}:{url.rsplit(':', 1)[1]}")

    bridge = Bridge(host=host)
    shown = f"[{host}]" if ":" in host else host
    bridge.web_url = f"http://{shown}:{bridge.fileserver_port}/static/"
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    devnull = os.open(os.devnull, os.O_WRONLY)  # the owner stops reading: nothing more on stdout
    os.dup2(devnull, 1)
    if parent is not None:

        def watch() -> None:
            if os.getppid() != parent:  # the owner is gone (even SIGKILLed): stop serving
                bridge.ioloop.stop()

        tornado.ioloop.PeriodicCallback(watch, PARENT_POLL_S * 1000).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


def main(argv: list[str] | None = None) -> None:
    """``python -m compliant_hand.viz.server --host HOST [--parent PID]``."""
    parser = argparse.ArgumentParser(description="meshcat server bound to one address")
    parser.add_argument("--host", default=LOOPBACK, help="address the web server listens on")
    parser.add_argument("--parent", type=int, default=None, help="stop when this process is gone")
    args = parser.parse_args(argv)
    serve(args.host, args.parent)


if __name__ == "__main__":
    main()
