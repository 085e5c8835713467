# Copyright 2026 The Lunar Lander Service Authors.
"""Test support: a real lander-server child process on ephemeral loopback ports, as
tests/support/server_process.h runs one for the C++ tests.

Environment: LANDER_SERVER_BINARY (the lander-server to run; ctest sets it).
"""

import os
import re
import select
import signal
import socket
import struct
import subprocess
import threading
import time
import urllib.request

READY = re.compile(r"lander-server listening grpc=(\S+) metrics=(\S+)")


# A prefix for a child's argv: the child gets SIGKILL when the thread that started it ends, so
# a test that dies leaves no servers behind. setpriv (util-linux, essential in Debian) sets
# that and execs, so Popen needs no preexec_fn. With one, CPython runs the at-fork hooks
# around its fork, grpcio's among them, in a process whose gRPC threads are live, which can
# abort it ("thd.h:148 assertion failed: state_ == FAILED") or hang it (seen in CI's ASan
# stage).
DIE_WITH_PARENT = ["setpriv", "--pdeathsig", "KILL", "--"]


class ServerProcess:
    """Starts lander-server with `args` (defaults: --listen/--metrics 127.0.0.1:0) and waits
    for its ready line. `address` and `metrics_address` are the real host:port."""

    def __init__(self, *args, startup_timeout=15.0, binary=None):
        binary = binary or os.environ["LANDER_SERVER_BINARY"]
        argv = DIE_WITH_PARENT + [binary]
        if "--listen" not in args:
            argv += ["--listen", "127.0.0.1:0"]
        if "--metrics" not in args:
            argv += ["--metrics", "127.0.0.1:0"]
        argv += [str(a) for a in args]
        self.process = subprocess.Popen(argv, stdout=subprocess.PIPE, text=True)
        ready, _, _ = select.select([self.process.stdout], [], [], startup_timeout)
        line = self.process.stdout.readline().strip() if ready else ""
        match = READY.fullmatch(line)
        if not match:
            self.process.kill()
            self.process.wait()
            raise RuntimeError(f"lander-server {argv} did not print its ready line, got {line!r}")
        self.address, self.metrics_address = match.group(1), match.group(2)

    def metric(self, name):
        """The value of an unlabelled metric from /metrics."""
        with urllib.request.urlopen(f"http://{self.metrics_address}/metrics", timeout=5) as r:
            body = r.read().decode()
        for line in body.splitlines():
            if line.startswith(name + " "):
                return float(line.split()[1])
        raise KeyError(f"metric {name} not found")

    def wait_metric(self, name, value, timeout=5.0):
        """Polls until metric `name` equals `value`; returns the last value seen."""
        deadline = time.monotonic() + timeout
        while True:
            seen = self.metric(name)
            if seen == value or time.monotonic() > deadline:
                return seen
            time.sleep(0.02)

    def stop(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process.stdout.close()
        return self.process.returncode


class ModuleServer:
    """One lander-server shared by the tests of a module, started and stopped by unittest's
    module fixtures:

        SERVER = ModuleServer("--max-envs-per-client", 16)
        setUpModule, tearDownModule = SERVER.start, SERVER.stop

    Other attributes (address, metric, wait_metric, ...) are those of the running
    ServerProcess."""

    def __init__(self, *args, **kwargs):
        self._args, self._kwargs, self._server = args, kwargs, None

    def start(self):
        self._server = ServerProcess(*self._args, **self._kwargs)

    def stop(self):
        if self._server is not None:
            self._server.stop()
            self._server = None

    def __getattr__(self, name):
        server = self.__dict__.get("_server")
        if server is None:
            raise AttributeError(f"{name}: the module's lander-server is not running")
        return getattr(server, name)


def free_port():
    """A loopback TCP port nobody listens on now (the kernel's pick)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Replica:
    """A lander-server that keeps its port across kill() / terminate() and restart(), as a
    replica behind a fixed address does. `args` are extra lander-server flags."""

    def __init__(self, *args):
        self._args = args
        self.port = free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.server = None
        self.restart()

    def restart(self):
        # The port may linger for a moment after the old process exits: retry briefly.
        for attempt in range(50):
            try:
                self.server = ServerProcess("--listen", self.address, *self._args)
                return
            except RuntimeError:
                if attempt == 49:
                    raise
                time.sleep(0.1)

    def kill(self):
        """SIGKILL: the process dies at once, its envs with it."""
        self.server.process.kill()
        self.server.process.wait()
        self.server.process.stdout.close()

    def terminate(self, timeout=30):
        """SIGTERM: the server drains (clients move) and exits; returns its exit code."""
        self.server.process.send_signal(signal.SIGTERM)
        code = self.server.process.wait(timeout=timeout)
        self.server.process.stdout.close()
        return code

    def stop(self):
        if self.server is not None and self.server.process.poll() is None:
            self.server.stop()


def address_list(replicas):
    """The gRPC target naming every replica ("ipv4:a:p,b:q,...")."""
    return "ipv4:" + ",".join(r.address for r in replicas)


class CuttableProxy:
    """A loopback TCP proxy to `upstream` ("host:port") whose cut() resets every connection
    through it at once, as a network cut does, and whose stall() makes them silent (bytes are
    swallowed, nothing is closed), as a blackhole or a frozen host does; new connections are
    taken afterwards either way."""

    def __init__(self, upstream):
        host, port = upstream.rsplit(":", 1)
        self._upstream = (host, int(port))
        self._listener = socket.create_server(("127.0.0.1", 0))
        self.address = "127.0.0.1:%d" % self._listener.getsockname()[1]
        self._lock = threading.Lock()
        self._sockets = []
        self._stalled = set()  # sockets whose bytes are swallowed
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                client, _ = self._listener.accept()
            except OSError:
                return
            try:
                server = socket.create_connection(self._upstream)
            except OSError:
                client.close()
                continue
            with self._lock:
                self._sockets += [client, server]
            for a, b in ((client, server), (server, client)):
                threading.Thread(target=self._pump, args=(a, b), daemon=True).start()

    def _pump(self, source, sink):
        try:
            while True:
                data = source.recv(65536)
                if not data:
                    break
                if source not in self._stalled:
                    sink.sendall(data)
        except OSError:
            pass
        for s in (source, sink):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def cut(self):
        """Resets (RST) every connection through the proxy."""
        with self._lock:
            sockets, self._sockets = self._sockets, []
        for s in sockets:
            try:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
                s.close()
            except OSError:
                pass

    def stall(self):
        """Every connection through the proxy goes silent in both directions, kept open."""
        with self._lock:
            self._stalled.update(self._sockets)

    def close(self):
        """Stops the proxy; every connection through it ends (shut down first: a close alone
        would wait for a stalled pump's recv, so a silenced server would never hear of it)."""
        self._listener.close()
        with self._lock:
            sockets = list(self._sockets)
        for s in sockets:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        self.cut()
