# Copyright 2026 The Lunar Lander Service Authors.
"""Errors are exceptions with the server's code and message, and a refused call changes
nothing; close / del / the context manager free the envs on the server (its metrics show 0
live); pickling is refused; RemoteEnv's gymnasium.Env contract; connection options."""

import copy
import os
import pickle
import signal
import unittest

import grpc
import numpy as np

import lander_client as lc
from lander_client import connection, errors
from lander_client import lander_pb2 as pb
from lander_client._session import Session
from lander_test_server import ModuleServer, ServerProcess

QUOTA = 16
SERVER = ModuleServer("--max-envs-per-client", QUOTA)
setUpModule, tearDownModule = SERVER.start, SERVER.stop


def make(num_envs, **kwargs):
    return lc.RemoteVectorEnv(num_envs, SERVER.address, client_id="errors-test", **kwargs)


class ErrorTest(unittest.TestCase):

    def tearDown(self):
        self.assertEqual(SERVER.wait_metric("lander_envs_live", 0), 0)

    def assert_refused(self, cls, code, fragment, call, *args, **kwargs):
        with self.assertRaises(cls) as caught:
            call(*args, **kwargs)
        self.assertEqual(caught.exception.code, code)
        self.assertIn(fragment, caught.exception.details)
        self.assertIn(fragment, str(caught.exception))
        return caught.exception

    def test_refused_steps_change_nothing(self):
        with make(3) as envs, make(3) as twin:
            envs.reset(seed=9)
            twin.reset(seed=9)
            error = self.assert_refused(lc.InvalidArgumentError, grpc.StatusCode.INVALID_ARGUMENT,
                                        "got 2 discrete actions", envs.step, [0, 1])
            self.assertIsInstance(error, ValueError)
            self.assert_refused(lc.InvalidArgumentError, grpc.StatusCode.INVALID_ARGUMENT,
                                "is 7, outside the discrete action space", envs.step, [0, 7, 1])
            self.assert_refused(lc.InvalidArgumentError, grpc.StatusCode.INVALID_ARGUMENT,
                                "is -1, outside", envs.step, [0, -1, 1])
            self.assert_refused(lc.InvalidArgumentError, grpc.StatusCode.INVALID_ARGUMENT,
                                "must be integers", envs.step, [0.5, 1, 1])
            # Still usable, and exactly where the twin that saw no bad request is.
            for t in range(5):
                got, want = envs.step([t % 4, 1, 2]), twin.step([t % 4, 1, 2])
                np.testing.assert_array_equal(got[0], want[0])
                np.testing.assert_array_equal(got[1], want[1])

    def test_refused_with_several_streams_steps_no_part(self):
        with make(4, streams=2) as envs, make(4) as twin:
            envs.reset(seed=3)
            twin.reset(seed=3)
            self.assert_refused(lc.InvalidArgumentError, grpc.StatusCode.INVALID_ARGUMENT,
                                "action of env 3 is 9", envs.step, [0, 0, 0, 9])
            self.assert_refused(lc.InvalidArgumentError, grpc.StatusCode.INVALID_ARGUMENT,
                                "got 3 discrete actions", envs.step, [0, 0, 0])
            np.testing.assert_array_equal(envs.step([1, 2, 3, 0])[0], twin.step([1, 2, 3, 0])[0])

    def test_continuous_not_finite(self):
        with make(2, continuous=True) as envs:
            envs.reset(seed=1)
            self.assert_refused(lc.InvalidArgumentError, grpc.StatusCode.INVALID_ARGUMENT,
                                "not finite", envs.step, [[0, 0], [np.nan, 0]])
            envs.step([[0, 0], [1, 0]])

    def test_step_before_reset(self):
        with make(2) as envs:
            self.assert_refused(lc.FailedPreconditionError, grpc.StatusCode.FAILED_PRECONDITION,
                                "has not been reset yet", envs.step, [0, 0])
            envs.reset(seed=0)
            envs.step([0, 0])

    def test_bad_options_at_make(self):
        self.assert_refused(lc.InvalidArgumentError, grpc.StatusCode.INVALID_ARGUMENT,
                            "gravity", make, 2, gravity=-20.0)
        self.assert_refused(lc.InvalidArgumentError, grpc.StatusCode.INVALID_ARGUMENT,
                            "", make, 0)

    def test_quota(self):
        with make(QUOTA - 2):
            self.assert_refused(lc.ResourceExhaustedError, grpc.StatusCode.RESOURCE_EXHAUSTED,
                                "", make, 4)
        with make(QUOTA):  # the refused make left nothing behind
            pass

    def test_not_found(self):
        channel = connection.make_channel(connection.ConnectionOptions(SERVER.address))
        session = Session(channel, (("x-lander-client-id", "errors-test"),))
        self.assert_refused(lc.NotFoundError, grpc.StatusCode.NOT_FOUND, "", session.call,
                            pb.SessionRequest(step=pb.StepRequest(vector_id=123456789,
                                                                  discrete_actions=[0])))
        self.assertIsInstance(session.call(pb.SessionRequest(get_spec=pb.GetSpecRequest())),
                              pb.Spec)  # the stream goes on
        session.end()
        channel.close()

    def test_unavailable(self):
        error = self.assert_refused(lc.UnavailableError, grpc.StatusCode.UNAVAILABLE,
                                    "could not connect", lc.RemoteVectorEnv, 1,
                                    "127.0.0.1:1", connect_timeout=0.3)
        self.assertIsInstance(error, ConnectionError)

    def test_server_gone_mid_session(self):
        server = ServerProcess()
        # No server comes back: the rebuild gives up after resume_timeout, the fault surfaces.
        envs = lc.RemoteVectorEnv(2, server.address, resume_timeout=1.0)
        envs.reset(seed=0)
        server.process.send_signal(signal.SIGKILL)
        server.stop()
        with self.assertRaises(lc.UnavailableError):
            envs.step([0, 0])
        with self.assertRaises(lc.UnavailableError):  # and every later call
            envs.step([0, 0])
        envs.close()  # does not raise

    def test_error_mapping(self):
        table = {
            grpc.StatusCode.INVALID_ARGUMENT: (lc.InvalidArgumentError, ValueError),
            grpc.StatusCode.NOT_FOUND: (lc.NotFoundError, LookupError),
            grpc.StatusCode.FAILED_PRECONDITION: (lc.FailedPreconditionError, RuntimeError),
            grpc.StatusCode.RESOURCE_EXHAUSTED: (lc.ResourceExhaustedError, RuntimeError),
            grpc.StatusCode.ABORTED: (lc.AbortedError, RuntimeError),
            grpc.StatusCode.UNAUTHENTICATED: (lc.UnauthenticatedError, PermissionError),
            grpc.StatusCode.PERMISSION_DENIED: (lc.PermissionDeniedError, PermissionError),
            grpc.StatusCode.UNAVAILABLE: (lc.UnavailableError, ConnectionError),
            grpc.StatusCode.DEADLINE_EXCEEDED: (lc.DeadlineExceededError, TimeoutError),
            grpc.StatusCode.INTERNAL: (lc.LanderError, RuntimeError),
        }
        for code, (cls, builtin) in table.items():
            for given in (code, code.value[0]):  # in-band errors carry the integer
                error = errors.error_for(given, "the message")
                self.assertIs(type(error), cls)
                self.assertIsInstance(error, builtin)
                self.assertIsInstance(error, lc.LanderError)
                self.assertEqual((error.code, error.details), (code, "the message"))


class LifecycleTest(unittest.TestCase):

    def test_close_del_and_context_manager_free_envs(self):
        envs = make(5)
        self.assertEqual(SERVER.wait_metric("lander_envs_live", 5), 5)
        envs.close()
        self.assertEqual(SERVER.wait_metric("lander_envs_live", 0), 0)
        envs.close()  # idempotent
        with self.assertRaises(lc.FailedPreconditionError):
            envs.reset()
        envs = make(3, streams=3)
        envs.reset(seed=0)
        self.assertEqual(SERVER.wait_metric("lander_envs_live", 3), 3)
        del envs
        self.assertEqual(SERVER.wait_metric("lander_envs_live", 0), 0)
        with make(4) as envs:
            envs.reset(seed=0)
            self.assertEqual(SERVER.wait_metric("lander_envs_live", 4), 4)
        self.assertTrue(envs.closed)
        self.assertEqual(SERVER.wait_metric("lander_envs_live", 0), 0)
        with lc.RemoteEnv(SERVER.address):
            self.assertEqual(SERVER.wait_metric("lander_envs_live", 1), 1)
        self.assertEqual(SERVER.wait_metric("lander_envs_live", 0), 0)

    def test_pickling_refused(self):
        with make(2) as envs, lc.RemoteEnv(SERVER.address) as env, \
                lc.make_sb3_vec_env(2, SERVER.address) as sb3:
            for obj in (envs, env, sb3):
                for attempt in (pickle.dumps, copy.deepcopy, copy.copy):
                    with self.assertRaises(TypeError) as caught:
                        attempt(obj)
                    self.assertIn("cannot be pickled", str(caught.exception))
                    self.assertIn("make a new env there", str(caught.exception))


class RemoteEnvTest(unittest.TestCase):

    def test_gymnasium_env_contract(self):
        with lc.RemoteEnv(SERVER.address, max_episode_steps=4) as env, make(1) as vector:
            self.assertEqual(env.observation_space.shape, (8,))
            self.assertEqual(env.action_space.n, 4)
            obs, info = env.reset(seed=12)
            self.assertEqual((obs.shape, obs.dtype, info), ((8,), np.float32, {}))
            np.testing.assert_array_equal(obs, vector.reset(seed=12)[0][0])
            for t in range(1, 5):
                obs, reward, terminated, truncated, info = env.step(np.int64(t % 4))
                self.assertEqual((obs.shape, obs.dtype), ((8,), np.float32))
                self.assertIs(type(reward), float)
                self.assertIs(type(terminated), bool)
                self.assertIs(type(truncated), bool)
                self.assertEqual(truncated, t == 4)
            with self.assertRaises(lc.FailedPreconditionError):
                env.step(0)  # the episode is over: reset first
            env.reset()
            env.step(0)
        with lc.make("LunarLanderContinuous-v3", SERVER.address) as env:
            self.assertEqual(env.max_episode_steps, 1000)
            self.assertEqual(env.action_space.shape, (2,))
            env.reset(seed=0)
            env.step(np.array([0.5, -0.2]))
        with self.assertRaises(TypeError):
            lc.RemoteEnv(SERVER.address, num_envs=2)

    def test_render(self):
        with lc.RemoteEnv(SERVER.address, render_mode="rgb_array") as env:
            env.reset(seed=0)
            frame = env.render()
            self.assertEqual((frame.shape, frame.dtype), ((400, 600, 3), np.uint8))


class ConnectionOptionsTest(unittest.TestCase):

    def test_metadata_and_token_sources(self):
        saved = os.environ.pop(connection.TOKEN_ENV, None)
        try:
            options = connection.ConnectionOptions(client_id="me")
            self.assertEqual(options.metadata(), (("x-lander-client-id", "me"),))
            os.environ[connection.TOKEN_ENV] = "from-env"
            self.assertIn(("authorization", "Bearer from-env"), options.metadata())
            options.token = "given"
            self.assertIn(("authorization", "Bearer given"), options.metadata())
            default = connection.ConnectionOptions().metadata()[0][1]
            self.assertEqual(default, connection.default_client_id())
        finally:
            os.environ.pop(connection.TOKEN_ENV, None)
            if saved is not None:
                os.environ[connection.TOKEN_ENV] = saved

    def test_tls_cert_needs_key(self):
        with self.assertRaises(ValueError):
            lc.RemoteVectorEnv(1, SERVER.address, tls_cert="/nonexistent.pem")

    def test_dns_round_robin_address(self):
        with lc.RemoteVectorEnv(2, f"dns:///{SERVER.address}", round_robin=True) as envs:
            self.assertEqual(envs.reset(seed=0)[0].shape, (2, 8))
            envs.step([0, 1])

    def test_unix_socket(self):
        path = f"/tmp/lander-python-test-{os.getpid()}.sock"
        server = ServerProcess("--listen", f"unix://{path}")
        try:
            with lc.RemoteVectorEnv(2, f"unix://{path}") as envs:
                self.assertEqual(envs.reset(seed=0)[0].shape, (2, 8))
        finally:
            server.stop()


if __name__ == "__main__":
    unittest.main()
