"""meshcat's server, started so that it listens on one address and dies with its parent.

meshcat 0.3.2 starts its server (``python -m meshcat.servers.zmqserver``) in a session of its
own (``start_new_session=True``), and the server's web app listens on every interface
(``app.listen(port)`` without an address) although the URL it prints says 127.0.0.1; a SIGTERM
or SIGKILL to the parent leaves it running. :func:`start` runs the same server
(``ZMQWebSocketBridge``) through this module instead:

- **One address.** The web server (the page and its websocket) listens on ``host`` only,
  127.0.0.1 unless the caller asks for another; the ZeroMQ command socket, which only the parent
  talks to, always listens on 127.0.0.1.
- **Dies with its parent.** The server stays in the parent's process group and session (a
  terminal's Ctrl-C or hang-up reaches both; it ignores SIGINT itself and leaves the order of
  shutdown to the parent). It exits when its stdin, a pipe only the parent holds, reaches end of
  file, which happens however the parent ends, SIGKILL included. On Linux it also asks the kernel
  to kill it when the parent dies (``prctl(PR_SET_PDEATHSIG, SIGKILL)``), which covers a pipe
  inherited by a forked child of the parent. The kernel's rule is per thread: the server dies
  when the *thread* that started it ends, so start a viewer you keep from a thread that lives as
  long as it (the main thread).
- **Its own address and a token.** Requests whose Host header is not the address the viewer
  was started on are refused (a page that rebinds its domain to 127.0.0.1 cannot open it), and
  every request needs the per-session token of the URL it prints (``?token=``, then a cookie
  for the page's scripts and websocket), the way Jupyter guards its server.
- **Stopped by the parent.** :func:`stop` kills it and waits; every server still running when
  the interpreter exits is stopped too (:mod:`atexit`). A SIGTERM handler is the application's
  choice (``fxtrbf play`` installs one); a library does not take signals over.

Run as ``python -m fxtrbf.analysis.viewer_server --host HOST --parent PID`` (:func:`start` runs the same
``main`` through ``python -c``), it prints
``zmq_url=...`` and ``web_url=...`` (or ``error=...``) on stdout and serves until its parent goes.
"""

from __future__ import annotations

import argparse
import atexit
import ipaddress
import os
import secrets
import selectors
import signal
import socket
import subprocess
import sys
import time
import warnings
import weakref
from dataclasses import dataclass
from pathlib import Path

from ..errors import InvalidParameter, ViewerError

#: The address the viewer listens on unless the caller asks for another.
LOCALHOST = "127.0.0.1"
#: Seconds to wait for a server to report its URLs.
START_TIMEOUT = 60.0

_RUNNING: weakref.WeakSet[subprocess.Popen] = weakref.WeakSet()


@dataclass(frozen=True)
class ViewerServer:
    """A running server: its process and the URLs it reported."""

    process: subprocess.Popen
    zmq_url: str
    web_url: str


def check_host(host: str) -> str:
    """``host`` if it is an address or name this machine can resolve (nothing is bound yet).

    Raises:
        InvalidParameter: ``host`` is not a string, is empty or holds spaces, or does not resolve.
    """
    if not isinstance(host, str) or not host or host != host.strip() or " " in host:
        raise InvalidParameter(f"host must be an address such as 127.0.0.1 (the default), got {host!r}")
    try:
        socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (OSError, UnicodeError) as error:
        raise InvalidParameter(f"host {host!r} is not an address of this machine ({error}); give an "
                               "IP address such as 127.0.0.1 (the default) or 0.0.0.0 (all)") from error
    return host


def is_loopback(host: str) -> bool:
    """Whether ``host`` is reachable from this machine only (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def start(host: str = LOCALHOST, *, timeout: float = START_TIMEOUT) -> ViewerServer:
    """Start a meshcat server listening on ``host``; returns once it reports its URLs.

    Args:
        host: Address the web page is served on (127.0.0.1: this machine only; 0.0.0.0: every
            interface, warned about).
        timeout: Seconds to wait for the server to start [s].

    Raises:
        InvalidParameter: ``host`` is not an address (:func:`check_host`).
        ViewerError: The server cannot listen on ``host``, or did not start in time.
    """
    check_host(host)
    if not is_loopback(host):
        warnings.warn(f"the viewer listens on {host}: anyone who can reach this machine there can "
                      "watch the scene (the default, 127.0.0.1, serves this machine only)",
                      stacklevel=2)
    # this fxtrbf, found last (it shadows nothing), even if it is not installed
    package_root = str(Path(__file__).resolve().parents[1])
    launch = (f"import sys; sys.path.append({package_root!r}); "
              "from fxtrbf.analysis.viewer_server import main; main()")
    # the session token goes through the environment (not the command line, which `ps` shows)
    environment = {**os.environ, TOKEN_VARIABLE: secrets.token_urlsafe(24)}
    process = subprocess.Popen(
        [sys.executable, "-u", "-c", launch, "--host", host, "--parent", str(os.getpid())],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=environment)
    _RUNNING.add(process)
    try:
        lines = _report(process, timeout)
    except BaseException:
        stop(process)
        raise
    if "error" in lines:
        stop(process)
        raise ViewerError(f"the viewer cannot listen on {host}: {lines['error']}; give an address "
                          "of this machine with --host (host= in Python), 127.0.0.1 by default")
    return ViewerServer(process, lines["zmq_url"], lines["web_url"])


def _report(process: subprocess.Popen, timeout: float) -> dict[str, str]:
    """The ``key=value`` lines the server prints on start, read with a deadline."""
    assert process.stdout is not None and process.stderr is not None
    deadline = time.monotonic() + timeout
    buffer = b""
    with selectors.DefaultSelector() as selector:
        selector.register(process.stdout, selectors.EVENT_READ)
        while True:
            lines = {}
            for line in buffer.decode(errors="replace").splitlines():
                key, _, value = line.partition("=")
                lines[key] = value
            if "error" in lines or {"zmq_url", "web_url"} <= lines.keys():
                return lines
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ViewerError(f"the meshcat server did not start within {timeout:g} s")
            if not selector.select(remaining):
                continue
            chunk = os.read(process.stdout.fileno(), 4096)
            if not chunk:
                process.wait(timeout=5)
                reason = process.stderr.read().decode(errors="replace").strip().splitlines()
                raise ViewerError(f"the meshcat server exited at start (status {process.returncode}): "
                                  f"{reason[-1] if reason else 'no message'}")
            buffer += chunk


def stop(process: subprocess.Popen) -> None:
    """Kill a server started by :func:`start` and wait for it; closes its pipes. Idempotent."""
    if process.poll() is None:
        process.kill()
    process.wait(timeout=10)
    for pipe in (process.stdin, process.stdout, process.stderr):
        if pipe is not None:
            pipe.close()
    _RUNNING.discard(process)


@atexit.register
def _stop_all() -> None:
    for process in list(_RUNNING):
        stop(process)


# ------------------------------------------------------------------ the server process
def _die_with(parent: int) -> None:
    """Exit when ``parent`` does: the kernel's parent-death signal (Linux), then a last check."""
    if sys.platform.startswith("linux"):
        import ctypes

        pr_set_pdeathsig = 1
        ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:  # the parent was gone before the kernel was asked
        sys.exit(0)


#: The environment variable through which :func:`start` hands the server its session token.
TOKEN_VARIABLE = "FXTRBF_VIEWER_TOKEN"
#: The cookie that carries the token after the page was opened with ``?token=``.
TOKEN_COOKIE = "fxtrbf_viewer_token"
#: Every Host header is accepted on a wildcard address (the token still guards the viewer).
_ANY_HOST = "*"


def _host_headers(host: str, port: int) -> set[str]:
    """The Host headers a browser sends to this server: its address (and loopback's names)."""
    if host in ("0.0.0.0", "::", ""):
        return {_ANY_HOST}
    shown = f"[{host}]" if ":" in host else host
    names = {f"{shown}:{port}"}
    if is_loopback(host):
        names |= {f"127.0.0.1:{port}", f"localhost:{port}", f"[::1]:{port}"}
    return names


def _guarded(handler: type, allowed: set[str], token: str) -> type:
    """``handler`` (a tornado RequestHandler class) refusing a foreign Host or a missing token.

    A page that rebinds its own domain to 127.0.0.1 (DNS rebinding) sends its own name as Host:
    refused (403). Every request needs the session token, as ``?token=`` (the URL the viewer
    printed; it then sets a cookie for the page's scripts and websocket, path ``/``) or as that
    cookie, the way Jupyter guards its server.
    """
    import hmac

    from tornado.web import HTTPError

    class Guarded(handler):  # type: ignore[misc, valid-type]
        def prepare(self):
            if _ANY_HOST not in allowed and self.request.host not in allowed:
                raise HTTPError(403, "this viewer serves its own address only")
            given = self.get_query_argument("token", None)
            if given is not None and hmac.compare_digest(given, token):
                self.set_cookie(TOKEN_COOKIE, token, path="/", httponly=True, samesite="Strict")
            elif not hmac.compare_digest(self.get_cookie(TOKEN_COOKIE) or "", token):
                raise HTTPError(403, "open the viewer with the URL fxtrbf printed (it has a token)")
            return super().prepare()

    Guarded.__name__ = f"Guarded{handler.__name__}"
    return Guarded


def _url(host: str, port: int) -> str:
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/static/"


def _serve(host: str, parent: int) -> None:
    """Run meshcat's bridge with its web app on ``host``, until stdin closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with(parent)
    try:
        with socket.create_server((host, 0)):  # can we listen there at all?
            pass
    except OSError as error:
        print(f"error={error.strerror or error}", flush=True)
        return
    import contextlib
    import functools
    import io

    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    token = os.environ.pop(TOKEN_VARIABLE, "") or secrets.token_urlsafe(24)
    allowed: set[str] = set()  # the Host headers of this server, once its port is known

    class Bridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            for rule in app.wildcard_router.rules:
                rule.target = _guarded(rule.target, allowed, token)
            app.listen = functools.partial(app.listen, address=host)  # meshcat gives no address
            return app

    with contextlib.redirect_stderr(io.StringIO()):  # meshcat prints "Port 7000 in use" per port
        bridge = Bridge(host=LOCALHOST)  # ZeroMQ on 127.0.0.1: only the parent talks to it
    allowed.update(_host_headers(host, bridge.fileserver_port))
    bridge.web_url = _url(host, bridge.fileserver_port) + f"?token={token}"
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    null = os.open(os.devnull, os.O_WRONLY)  # nobody reads our output from now on
    os.dup2(null, 1)
    os.dup2(null, 2)
    os.close(null)

    def parent_gone(fd, events):
        if not os.read(fd, 4096):  # end of file: the parent closed the pipe or died
            bridge.ioloop.stop()

    bridge.ioloop.add_handler(sys.stdin.fileno(), parent_gone, bridge.ioloop.READ)
    bridge.run()


def main(argv: list[str] | None = None) -> None:
    """Entry point of the server process (``python -m fxtrbf.analysis.viewer_server``)."""
    parser = argparse.ArgumentParser(prog="python -m fxtrbf.analysis.viewer_server")
    parser.add_argument("--host", default=LOCALHOST)
    parser.add_argument("--parent", type=int, required=True)
    args = parser.parse_args(argv)
    _serve(args.host, args.parent)
    os._exit(0)  # no interpreter shutdown: ZeroMQ's context could wait on its open socket


if __name__ == "__main__":
    main()
