"""The live viewer: reachable on 127.0.0.1 only (unless asked), gone with its parent, bounded fps.

Only loopback addresses are ever connected to. Listening sockets are read from the kernel's
tables (``/proc/net/tcp``, ``/proc/net/tcp6``), processes from ``/proc``: Linux only.
"""

import ipaddress
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from fxtrbf.analysis import playback, viewer_server
from fxtrbf.app.cli import main
from fxtrbf.errors import InvalidParameter, ViewerError
from tests.test_playback import paper_run  # noqa: F401  (the fixture: a 2.5 s run of the paper's arm)

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
LISTEN = "0A"


def listening_addresses(port):
    """The local addresses with a TCP socket listening on ``port``, from the kernel's tables."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except FileNotFoundError:
            continue
        for row in rows:
            fields = row.split()
            address, port_hex = fields[1].split(":")
            if fields[3] != LISTEN or int(port_hex, 16) != port:
                continue
            raw = bytes.fromhex(address)  # 32-bit words in host byte order
            if sys.byteorder == "little":
                raw = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
            found.append(str(ipaddress.ip_address(raw)))
    return found


def port_of(url):
    return int(url.rsplit(":", 1)[1].split("/")[0])


def accepts(host, port):
    try:
        with socket.create_connection((host, port), timeout=2):
            return True
    except OSError:
        return False


def children(pid):
    """PIDs whose parent is ``pid`` (from /proc/*/stat; the command name may hold spaces)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def alive(pid):
    """Running (a zombie that nobody reaps is dead)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


def test_the_live_server_listens_on_loopback_only():
    viewer = playback._viewer()
    try:
        url = viewer.url()
        assert url.startswith("http://127.0.0.1:")
        web, command = port_of(url), port_of(viewer.window.zmq_url)
        assert listening_addresses(web) == ["127.0.0.1"]  # not 0.0.0.0, ::, or another address
        assert listening_addresses(command) == ["127.0.0.1"]
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.status == 200
        server = viewer.window.server_proc.pid
        assert os.getpgid(server) == os.getpgid(0)  # in our process group, not a session of its own
    finally:
        playback._close(viewer)
    assert not alive(server)  # (its port may be taken at once by another test's server)


def test_host_chooses_the_address():
    viewer = playback._viewer("127.0.0.2")  # another loopback address: nothing leaves the machine
    try:
        url = viewer.url()
        web = port_of(url)
        assert url.startswith("http://127.0.0.2:")
        assert listening_addresses(web) == ["127.0.0.2"]
        assert listening_addresses(port_of(viewer.window.zmq_url)) == ["127.0.0.1"]
        assert accepts("127.0.0.2", web) and not accepts("127.0.0.1", web)
    finally:
        playback._close(viewer)


def test_an_address_that_is_not_this_machines_is_refused():
    with pytest.warns(UserWarning, match="anyone who can reach this machine"), \
            pytest.raises(ViewerError, match="cannot listen on 192.0.2.1"):
        viewer_server.start("192.0.2.1")  # TEST-NET-1: documentation only, on no machine
    for host in ("", "not a host", " 127.0.0.1", 7000):
        with pytest.raises(InvalidParameter, match="host"):
            viewer_server.check_host(host)


def test_play_refuses_a_bad_host_or_fps_at_once(tmp_path, capsys):
    missing = str(tmp_path / "missing.npz")  # the options are refused before it is even read
    for fps in ("1e7", "0", "nan", "-5", "241"):
        assert main(["play", missing, "--fps", fps]) == 2
        error = capsys.readouterr().err
        assert "--fps must lie in [1, 240] frames per simulated second" in error, error
    assert main(["play", missing, "--host", "not a host"]) == 2
    assert "host must be an address" in capsys.readouterr().err
    assert main(["play", missing, "--host", "127.0.0.1", "--html", str(tmp_path / "r.html")]) == 2
    assert "--host applies to the live viewer" in capsys.readouterr().err


def test_fps_is_bounded_in_python_too(paper_run):  # noqa: F811
    assert len(playback.frame_indices(paper_run, 240)) == int(paper_run.t[-1] * 240) + 1
    for fps in (1e7, 0.5, float("inf"), True):
        with pytest.raises(InvalidParameter, match=r"fps must lie in \[1, 240\]"):
            playback.frame_indices(paper_run, fps)
    with pytest.raises(InvalidParameter, match="fps"):
        playback.play(paper_run, fps=1e7, on_url=lambda url: None)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_killing_fxtrbf_play_leaves_no_server(paper_run, tmp_path, signum):  # noqa: F811
    path = paper_run.save(tmp_path / "run")
    process = subprocess.Popen([sys.executable, "-m", "fxtrbf.app.cli", "play", str(path),
                                "--wait", "60"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = process.stdout.readline()
        assert "meshcat viewer: http://127.0.0.1:" in line, process.stderr.read()[-2000:]
        port = port_of(line.split()[2])
        servers = [pid for pid in children(process.pid)
                   if b"fxtrbf.analysis.viewer_server" in Path(f"/proc/{pid}/cmdline").read_bytes()]
        assert len(servers) == 1 and accepts("127.0.0.1", port)
        os.kill(process.pid, signum)
        status = process.wait(timeout=30)
        assert status == (128 + signal.SIGTERM if signum == signal.SIGTERM else -signal.SIGKILL)
        deadline = time.monotonic() + 15
        while alive(servers[0]) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not alive(servers[0]), "the viewer's server outlived fxtrbf play"
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        for pid in children(process.pid):  # pragma: no cover - only if the test failed
            os.kill(pid, signal.SIGKILL)


def _status(port: int, path: str, host_header: str, cookie: str | None = None,
            websocket: bool = False) -> tuple[int, str]:
    """A raw request to the viewer on 127.0.0.1:``port``: its status and Set-Cookie header."""
    import http.client

    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    headers = {"Host": host_header}
    if cookie:
        headers["Cookie"] = cookie
    if websocket:
        headers.update({"Upgrade": "websocket", "Connection": "Upgrade",
                        "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==",
                        "Sec-WebSocket-Version": "13"})
    try:
        connection.request("GET", path, headers=headers)
        response = connection.getresponse()
        return response.status, response.getheader("Set-Cookie") or ""
    finally:
        connection.close()


def test_a_forged_host_or_a_missing_token_is_refused():
    viewer = playback._viewer()
    try:
        url = viewer.url()
        port = port_of(url)
        assert "?token=" in url
        path = url.split(f":{port}", 1)[1]  # /static/?token=...
        token = path.split("token=", 1)[1]
        own, forged = f"127.0.0.1:{port}", f"rebound.example:{port}"
        # the page: with its token from its own address only
        status, cookie = _status(port, path, own)
        assert status == 200 and viewer_server.TOKEN_COOKIE in cookie and "Path=/" in cookie
        assert _status(port, path, forged)[0] == 403  # DNS rebinding: a foreign Host
        assert _status(port, "/static/", own)[0] == 403  # no token
        assert _status(port, "/static/?token=guess", own)[0] == 403
        session = f"{viewer_server.TOKEN_COOKIE}={token}"
        assert _status(port, "/static/main.min.js", own, session)[0] == 200  # the page's scripts
        # the websocket: the cookie and the own Host, or nothing
        assert _status(port, "/", own, session, websocket=True)[0] == 101
        assert _status(port, "/", forged, session, websocket=True)[0] == 403
        assert _status(port, "/", own, None, websocket=True)[0] == 403
    finally:
        playback._close(viewer)
