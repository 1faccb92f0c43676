"""The live viewer's server: every listening socket on 127.0.0.1, and it ends with its command.

meshcat 0.3.2's own server listens on 0.0.0.0 and :: (its web socket) although its URL
says 127.0.0.1; these tests look at the sockets the server process really listens on,
so they fail against that server (checked by hand: ``meshcat.Visualizer()`` gives
``[('127.0.0.1', 6000), ('0.0.0.0', 7000), ('::', 7000)]``).
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("meshcat")
psutil = pytest.importorskip("psutil")

from compliant_hand.viz import server as S  # noqa: E402
from compliant_hand.viz.viewer import start_server  # noqa: E402

URL = re.compile(r"meshcat viewer: http://([\d.]+):(\d+)/static/")


def _listening(pid: int) -> list[tuple[str, int]]:
    """(address, port) of every listening TCP socket of ``pid`` and its children."""
    procs = [psutil.Process(pid), *psutil.Process(pid).children(recursive=True)]
    return sorted(
        (c.laddr.ip, c.laddr.port)
        for p in procs
        for c in p.net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN
    )


def _port_free(port: int, host: str = "127.0.0.1") -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def test_every_listening_socket_is_on_loopback(capsys):
    vis = start_server()
    try:
        server = vis.window.server
        sockets = _listening(server.pid)
        assert len(sockets) >= 2, sockets  # the web server and the ZMQ socket: nothing vacuous
        assert {ip for ip, _ in sockets} == {"127.0.0.1"}, sockets  # no 0.0.0.0, no ::
        assert server.port in {port for _, port in sockets}
        assert vis.url() == f"http://127.0.0.1:{server.port}/static/"
        assert vis.url() in capsys.readouterr().out
        vis["/probe"].set_property("visible", False)  # the ZMQ link works
        import urllib.request

        with urllib.request.urlopen(vis.url(), timeout=10) as page:
            assert page.status == 200
    finally:
        vis.window.close()
    assert not server.running()
    assert _port_free(server.port)


def test_an_explicit_host_is_used_and_a_network_host_is_warned_about(capsys):
    vis = start_server("127.0.0.2")  # another loopback address: no warning, but really that address
    try:
        sockets = _listening(vis.window.server.pid)
        web = [ip for ip, port in sockets if port == vis.window.server.port]
        assert web == ["127.0.0.2"] and {ip for ip, _ in sockets} <= {"127.0.0.1", "127.0.0.2"}
        assert "warning" not in capsys.readouterr().err
    finally:
        vis.window.close()
    assert S.network_warning("127.0.0.1") is None and S.network_warning("localhost") is None
    assert "every network interface" in S.network_warning("0.0.0.0")
    assert "reach this machine" in S.network_warning("192.168.1.5")


def test_server_stops_when_its_owner_is_killed():
    """Even SIGKILL of the owner (no clean-up at all) does not leave the server running."""
    code = (
        "from compliant_hand.viz.server import ViewerServer\n"
        "s = ViewerServer.start()\n"
        "print(s.pid, s.port, flush=True)\n"
        "import time; time.sleep(60)\n"
    )
    owner = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        pid, port = map(int, owner.stdout.readline().split())
        assert psutil.pid_exists(pid)
        owner.kill()
        owner.wait(timeout=10)
        psutil.Process(pid).wait(timeout=10)  # gone within the parent-poll period
    finally:
        owner.kill()
    assert _port_free(port)


@pytest.fixture(scope="module")
def episode(tmp_path_factory) -> Path:
    import dataclasses

    from compliant_hand.controllers.registry import make_controller
    from compliant_hand.rollout import run_episode
    from compliant_hand.scenarios import make_task

    task = make_task("turn_cap")
    task.spec = dataclasses.replace(task.spec, duration=0.3)
    path = tmp_path_factory.mktemp("sockets") / "episode.npz"
    return run_episode(task, make_controller("fixed", task.hand)).save(path)


@pytest.mark.parametrize(
    ("sig", "after"),
    [(signal.SIGTERM, "meshcat viewer"), (signal.SIGTERM, "replay loaded"), (signal.SIGINT, "replay loaded")],
    ids=["SIGTERM-at-url", "SIGTERM-when-loaded", "SIGINT-when-loaded"],
)
def test_replay_server_ends_with_the_command(episode, sig, after):
    cmd = [sys.executable, "-m", "compliant_hand.cli", "replay", str(episode)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port, lines, deadline = None, [], time.monotonic() + 60
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            assert line, f"the command ended early: {lines} {proc.stderr.read()}"
            lines.append(line)
            if m := URL.search(line):
                port = int(m.group(2))
                assert m.group(1) == "127.0.0.1"
            if after in line:
                break
        assert port is not None, lines
        servers = psutil.Process(proc.pid).children(recursive=True)
        assert servers and all("compliant_hand.viz.server" in " ".join(s.cmdline()) for s in servers)
        assert all(ip == "127.0.0.1" for ip, _ in _listening(proc.pid))
        os.kill(proc.pid, sig)
        proc.wait(timeout=30)
        gone, alive = psutil.wait_procs(servers, timeout=10)
        assert not alive, f"server processes left running: {alive}"
        assert _port_free(port)
        assert "Traceback" not in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
