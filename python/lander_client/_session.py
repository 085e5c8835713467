# Copyright 2026 The Lunar Lander Service Authors.
"""One Session stream: requests are queued (so several can be on the wire before any reply is
read) and exactly one reply comes back per request, in order. Requests and replies are raw
bytes; _wire and lander_pb2 encode and decode them.

Thread-safety: one thread at a time per Session (gRPC's own thread drains the request queue;
the module's watchdog thread only cancels a stream whose reply is overdue).
"""

import os
import queue
import threading
import time
import weakref

import grpc

from lander_client import errors
from lander_client import lander_pb2 as pb

SESSION_METHOD = "/lander.v1.LanderService/Session"
_END = None  # the request iterator's sentinel: half-closes the stream


def _identity(data):
    return data


class _Watchdog:
    """One daemon thread per process that cancels the streams of sessions whose awaited reply
    is overdue (gRPC Python's stream iterator has no per-read timeout). A receive costs two
    attribute writes; the thread starts with the first session that has a reply timeout."""

    TICK = 0.1  # seconds between checks: a timeout fires up to this late

    def __init__(self):
        self._sessions = weakref.WeakSet()
        self._lock = threading.Lock()
        self._thread = None

    def watch(self, session):
        with self._lock:
            self._sessions.add(session)
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="lander-session-watchdog",
                                                daemon=True)
                self._thread.start()

    def after_fork_in_child(self):
        """The thread does not survive fork(), and the parent's sessions are not the child's:
        start afresh, so that the child's first timed session starts its own thread."""
        self._sessions = weakref.WeakSet()
        self._lock = threading.Lock()
        self._thread = None

    def _run(self):
        while True:
            time.sleep(self.TICK)
            now = time.monotonic()
            with self._lock:
                overdue = [s for s in self._sessions if s.overdue(now)]
            for session in overdue:
                session.expire(now)


_WATCHDOG = _Watchdog()
os.register_at_fork(after_in_child=_WATCHDOG.after_fork_in_child)


class Session:
    """A live Session stream on `channel`, sending `metadata` once at its start. With
    `reply_timeout` (seconds), a receive that waits longer cancels the stream and raises
    DeadlineExceededError, now and on every later call: a server that went silent without
    closing the connection (a blackhole, a frozen host) breaks the stream instead of
    blocking the caller forever."""

    def __init__(self, channel, metadata, reply_timeout=None):
        self._requests = queue.SimpleQueue()
        call = channel.stream_stream(SESSION_METHOD, request_serializer=_identity,
                                     response_deserializer=_identity)
        self._responses = call(iter(self._requests.get, _END), metadata=metadata)
        self._broken = None
        self._ended = False
        self.pending = 0
        self._reply_timeout = reply_timeout
        self._deadline = None  # monotonic time the awaited reply is due by; None: not waiting
        self._expired = False
        if reply_timeout is not None:
            _WATCHDOG.watch(self)

    def overdue(self, now):
        deadline = self._deadline
        return deadline is not None and now > deadline

    def expire(self, now):
        """Called by the watchdog: if the awaited reply is still overdue, the blocked receive
        raises."""
        if self.overdue(now):
            self._expired = True
            self._responses.cancel()

    def send(self, data):
        """Queues one serialized SessionRequest."""
        if self._broken is not None:
            raise self._broken
        self._requests.put(data)
        self.pending += 1

    def send_message(self, request):
        self.send(request.SerializeToString())

    def receive(self):
        """The serialized reply to the oldest pending request. A broken stream raises the
        stream's error (UnavailableError when the server went away), now and on every later
        call."""
        if self._broken is not None:
            raise self._broken
        if self._reply_timeout is not None:
            self._deadline = time.monotonic() + self._reply_timeout
        try:
            data = next(self._responses)
        except grpc.RpcError as error:
            self._broken = (self._overdue_error() if self._expired
                            else errors.from_rpc_error(error))
        except StopIteration:
            self._broken = errors.UnavailableError(
                "the server ended the session stream; its envs are gone, make a new env")
        finally:
            self._deadline = None
        if self._broken is not None:
            self.pending = 0
            raise self._broken
        self.pending -= 1
        return data

    def _overdue_error(self):
        return errors.DeadlineExceededError(
            f"no reply on the session stream within {self._reply_timeout:g} s (step_timeout): "
            "the server or the network went silent; the stream was cancelled")

    def call(self, request):
        """Sends `request` (a pb.SessionRequest), waits, and returns the reply's sub-message,
        raising the in-band error as a LanderError."""
        self.send_message(request)
        return unwrap(pb.SessionResponse.FromString(self.receive()))

    @property
    def broken(self):
        return self._broken is not None

    def gone(self):
        """Whether the stream has ended (broken, or finished by the server, e.g. because it
        went away), without reading from it."""
        return self._broken is not None or (not self._ended and self._responses.done())

    def end(self):
        """Half-closes the stream and waits for the server to finish it (at most the reply
        timeout). Idempotent."""
        if self._ended:
            return
        self._ended = True
        self._requests.put(_END)
        if self._broken is None:
            if self._reply_timeout is not None:  # a silent server must not hang the close
                self._deadline = time.monotonic() + self._reply_timeout
            try:
                for _ in self._responses:
                    pass
            except grpc.RpcError:
                pass
            finally:
                self._deadline = None
        self._responses.cancel()


    def abort(self):
        """Cancels the stream without waiting for anything (the server closes the stream's
        vectors when it ends). Safe in __del__ and at interpreter exit."""
        if self._ended:
            return
        self._ended = True
        self._requests.put(_END)
        self._responses.cancel()


def unwrap(response):
    """The set sub-message of a pb.SessionResponse; an in-band error raises."""
    kind = response.WhichOneof("response")
    if kind == "error":
        raise errors.error_for(response.error.code, response.error.message)
    if kind is None:
        raise errors.LanderError("the server sent an empty SessionResponse")
    return getattr(response, kind)
