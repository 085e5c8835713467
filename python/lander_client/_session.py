# Copyright 2026 The Lunar Lander Service Authors.
"""One Session stream: requests are queued (so several can be on the wire before any reply is
read) and exactly one reply comes back per request, in order. Requests and replies are raw
bytes; _wire and lander_pb2 encode and decode them.

Thread-safety: one thread at a time per Session (gRPC's own thread drains the request queue).
"""

import queue

import grpc

from lander_client import errors
from lander_client import lander_pb2 as pb

SESSION_METHOD = "/lander.v1.LanderService/Session"
_END = None  # the request iterator's sentinel: half-closes the stream


def _identity(data):
    return data


class Session:
    """A live Session stream on `channel`, sending `metadata` once at its start."""

    def __init__(self, channel, metadata):
        self._requests = queue.SimpleQueue()
        call = channel.stream_stream(SESSION_METHOD, request_serializer=_identity,
                                     response_deserializer=_identity)
        self._responses = call(iter(self._requests.get, _END), metadata=metadata)
        self._broken = None
        self._ended = False
        self.pending = 0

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
        try:
            data = next(self._responses)
        except grpc.RpcError as error:
            self._broken = errors.from_rpc_error(error)
        except StopIteration:
            self._broken = errors.UnavailableError(
                "the server ended the session stream; its envs are gone, make a new env")
        if self._broken is not None:
            self.pending = 0
            raise self._broken
        self.pending -= 1
        return data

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
        """Half-closes the stream and waits for the server to finish it. Idempotent."""
        if self._ended:
            return
        self._ended = True
        self._requests.put(_END)
        try:
            for _ in self._responses:
                pass
        except grpc.RpcError:
            pass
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
