#!/usr/bin/env python3
# Copyright 2026 The Lunar Lander Service Authors.
"""An independent client: Python with Debian's python3-grpcio and stubs generated from
proto/lander/v1/lander.proto by protoc + grpc_python_plugin at build time. Starts its own
lander-server on ephemeral loopback ports, then makes, resets and steps envs over unary calls
and over the Session stream, and checks the status codes of bad requests. A second server runs
with TLS (certificates from scripts/make-test-pki.sh) and bearer tokens (--auth-tokens), reached
with grpc.ssl_channel_credentials and grpc.access_token_call_credentials.

Environment: LANDER_SERVER_BINARY (the lander-server to run); PYTHONPATH must contain the
generated stubs (lander/v1/lander_pb2.py, lander_pb2_grpc.py, health_pb2.py, health_pb2_grpc.py).
"""

import os
import hashlib
import queue
import re
import secrets
import select
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import grpc

import health_pb2
import health_pb2_grpc
from lander.v1 import lander_pb2
from lander.v1 import lander_pb2_grpc

OBS = 8
SERVER = None
ADDRESS = None


REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def start_server(*flags):
    """Starts lander-server on ephemeral loopback ports; returns (process, grpc address)."""
    binary = os.environ["LANDER_SERVER_BINARY"]
    server = subprocess.Popen(
        [binary, "--listen", "127.0.0.1:0", "--metrics", "127.0.0.1:0", *flags],
        stdout=subprocess.PIPE, text=True)
    ready, _, _ = select.select([server.stdout], [], [], 15.0)
    line = server.stdout.readline().strip() if ready else ""
    match = re.fullmatch(r"lander-server listening grpc=(\S+) metrics=(\S+)", line)
    if not match:
        server.kill()
        raise RuntimeError(f"lander-server did not print its ready line, got {line!r}")
    return server, match.group(1)


def stop_server(server):
    server.send_signal(signal.SIGTERM)
    try:
        code = server.wait(timeout=15)
    except subprocess.TimeoutExpired:
        server.kill()
        raise
    if code != 0:
        raise RuntimeError(f"lander-server exited with {code} after SIGTERM")


def setUpModule():
    global SERVER, ADDRESS
    SERVER, ADDRESS = start_server()


def tearDownModule():
    stop_server(SERVER)


class SessionStream:
    """A Session call fed from a queue, so requests can be sent before replies are read."""

    def __init__(self, stub):
        self._requests = queue.Queue()
        self._responses = stub.Session(iter(self._requests.get, None), timeout=30)

    def send(self, **request):
        self._requests.put(lander_pb2.SessionRequest(**request))

    def receive(self):
        return next(self._responses)

    def close(self):
        self._requests.put(None)
        for _ in self._responses:
            pass


class PythonClientTest(unittest.TestCase):

    def setUp(self):
        self.channel = grpc.insecure_channel(ADDRESS)
        self.stub = lander_pb2_grpc.LanderServiceStub(self.channel)
        self.meta = (("x-lander-client-id", "python-test"),)

    def tearDown(self):
        self.channel.close()

    def call(self, method, request):
        return getattr(self.stub, method)(request, timeout=10, metadata=self.meta)

    def test_spec(self):
        spec = self.call("GetSpec", lander_pb2.GetSpecRequest())
        self.assertEqual(spec.env_id, "LunarLander-v3")
        self.assertEqual(spec.discrete_actions, 4)
        self.assertEqual(list(spec.observation_space.shape), [OBS])
        self.assertEqual(len(spec.observation_space.low), OBS)

    def test_health_serving(self):
        health = health_pb2_grpc.HealthStub(self.channel)
        reply = health.Check(health_pb2.HealthCheckRequest(), timeout=5)
        self.assertEqual(reply.status, health_pb2.HealthCheckResponse.SERVING)

    def unary_episode(self, seed, actions):
        made = self.call("Make", lander_pb2.MakeRequest(num_envs=2))
        self.assertEqual(made.num_envs, 2)
        vid = made.vector_id
        reset = self.call("Reset", lander_pb2.ResetRequest(vector_id=vid, seed=seed))
        frames = [list(reset.observations)]
        rewards = []
        for a in actions:
            step = self.call("Step", lander_pb2.StepRequest(vector_id=vid, discrete_actions=a))
            self.assertEqual(len(step.observations), 2 * OBS)
            self.assertEqual(len(step.rewards), 2)
            self.assertEqual(len(step.terminated), 2)
            self.assertEqual(len(step.truncated), 2)
            frames.append(list(step.observations))
            rewards.append(list(step.rewards))
        return vid, frames, rewards

    def test_unary_and_session_agree(self):
        actions = [[(t * 7 + i) % 4 for i in range(2)] for t in range(30)]
        vid, unary_frames, unary_rewards = self.unary_episode(123, actions)
        self.call("Close", lander_pb2.CloseRequest(vector_id=vid))

        session = SessionStream(self.stub)
        # Everything pipelined: make, reset and all steps before reading a single reply.
        session.send(make=lander_pb2.MakeRequest(num_envs=2))
        made = session.receive()
        self.assertEqual(made.WhichOneof("response"), "make")
        svid = made.make.vector_id
        session.send(reset=lander_pb2.ResetRequest(vector_id=svid, seed=123))
        for a in actions:
            session.send(step=lander_pb2.StepRequest(vector_id=svid, discrete_actions=a))
        reply = session.receive()
        self.assertEqual(reply.WhichOneof("response"), "reset")
        session_frames = [list(reply.reset.observations)]
        session_rewards = []
        for _ in actions:
            reply = session.receive()
            self.assertEqual(reply.WhichOneof("response"), "step")
            session_frames.append(list(reply.step.observations))
            session_rewards.append(list(reply.step.rewards))
        session.close()
        self.assertEqual(unary_frames, session_frames)
        self.assertEqual(unary_rewards, session_rewards)
        # The episode moved: a lander falling under gravity changes its observation.
        self.assertNotEqual(unary_frames[0], unary_frames[-1])

    def test_wrong_action_count_is_invalid_argument(self):
        vid = self.call("Make", lander_pb2.MakeRequest(num_envs=2)).vector_id
        self.call("Reset", lander_pb2.ResetRequest(vector_id=vid, seed=1))
        with self.assertRaises(grpc.RpcError) as caught:
            self.call("Step", lander_pb2.StepRequest(vector_id=vid, discrete_actions=[0]))
        self.assertEqual(caught.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertTrue(caught.exception.details())
        # The vector still works, and after Close it is gone.
        self.call("Step", lander_pb2.StepRequest(vector_id=vid, discrete_actions=[0, 2]))
        self.call("Close", lander_pb2.CloseRequest(vector_id=vid))
        with self.assertRaises(grpc.RpcError) as caught:
            self.call("Step", lander_pb2.StepRequest(vector_id=vid, discrete_actions=[0, 2]))
        self.assertEqual(caught.exception.code(), grpc.StatusCode.NOT_FOUND)

    def test_session_errors_are_in_band(self):
        session = SessionStream(self.stub)
        session.send(make=lander_pb2.MakeRequest(num_envs=3))
        vid = session.receive().make.vector_id
        session.send(step=lander_pb2.StepRequest(vector_id=vid, discrete_actions=[0, 0, 0]))
        reply = session.receive()
        self.assertEqual(reply.WhichOneof("response"), "error")
        self.assertEqual(reply.error.code, grpc.StatusCode.FAILED_PRECONDITION.value[0])
        session.send(reset=lander_pb2.ResetRequest(vector_id=vid, seed=4))
        session.send(step=lander_pb2.StepRequest(vector_id=vid, discrete_actions=[1, 2]))
        session.send(step=lander_pb2.StepRequest(vector_id=vid, discrete_actions=[1, 2, 3]))
        self.assertEqual(session.receive().WhichOneof("response"), "reset")
        reply = session.receive()
        self.assertEqual(reply.WhichOneof("response"), "error")
        self.assertEqual(reply.error.code, grpc.StatusCode.INVALID_ARGUMENT.value[0])
        reply = session.receive()
        self.assertEqual(reply.WhichOneof("response"), "step")
        self.assertEqual(len(reply.step.observations), 3 * OBS)
        session.close()


class SecureServerTest(unittest.TestCase):
    """TLS and a bearer token, as an operator would expose the server (docs/security.md)."""

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory(prefix="lander-python-tls-")
        pki = cls.dir.name
        subprocess.run(["bash", os.path.join(REPO, "scripts", "make-test-pki.sh"), pki],
                       check=True, stdout=subprocess.DEVNULL)
        cls.token = secrets.token_hex(32)
        tokens = os.path.join(pki, "tokens")
        with open(tokens, "w") as f:
            f.write(hashlib.sha256(cls.token.encode()).hexdigest() + " python max_envs=8\n")
        with open(os.path.join(pki, "ca.pem"), "rb") as f:
            cls.ca = f.read()
        cls.server, cls.address = start_server(
            "--tls-cert", os.path.join(pki, "server.pem"),
            "--tls-key", os.path.join(pki, "server.key"), "--auth-tokens", tokens)

    @classmethod
    def tearDownClass(cls):
        stop_server(cls.server)
        cls.dir.cleanup()

    def stub(self, token):
        credentials = grpc.ssl_channel_credentials(root_certificates=self.ca)
        if token is not None:
            credentials = grpc.composite_channel_credentials(
                credentials, grpc.access_token_call_credentials(token))
        channel = grpc.secure_channel(self.address, credentials)
        self.addCleanup(channel.close)
        return lander_pb2_grpc.LanderServiceStub(channel)

    def test_token_over_tls_makes_and_steps(self):
        session = SessionStream(self.stub(self.token))
        session.send(make=lander_pb2.MakeRequest(num_envs=2))
        vid = session.receive().make.vector_id
        session.send(reset=lander_pb2.ResetRequest(vector_id=vid, seed=1))
        session.send(step=lander_pb2.StepRequest(vector_id=vid, discrete_actions=[0, 1]))
        self.assertEqual(session.receive().WhichOneof("response"), "reset")
        self.assertEqual(len(session.receive().step.observations), 2 * OBS)
        # The token's max_envs=8 is this client's quota.
        session.send(make=lander_pb2.MakeRequest(num_envs=7))
        reply = session.receive()
        self.assertEqual(reply.error.code, grpc.StatusCode.RESOURCE_EXHAUSTED.value[0])
        session.close()

    def test_missing_or_wrong_token_is_unauthenticated(self):
        for token in (None, secrets.token_hex(32)):
            with self.assertRaises(grpc.RpcError) as caught:
                self.stub(token).GetSpec(lander_pb2.GetSpecRequest(), timeout=10)
            self.assertEqual(caught.exception.code(), grpc.StatusCode.UNAUTHENTICATED)

    def test_plaintext_is_refused(self):
        channel = grpc.insecure_channel(self.address)
        self.addCleanup(channel.close)
        with self.assertRaises(grpc.RpcError) as caught:
            lander_pb2_grpc.LanderServiceStub(channel).GetSpec(
                lander_pb2.GetSpecRequest(), timeout=10,
                metadata=(("authorization", "Bearer " + self.token),))
        self.assertEqual(caught.exception.code(), grpc.StatusCode.UNAVAILABLE)


if __name__ == "__main__":
    unittest.main(verbosity=2)
