# Copyright 2026 The Lunar Lander Service Authors.
"""Resumption against real lander-server replicas: envs whose server is killed (-9),
restarted or drained (SIGTERM) mid-episode are rebuilt on another replica (or the same one
back) and their trajectories (observations, rewards, flags, final observations) equal an
undisturbed run's element by element, in every autoreset mode, both step transports, the
continuous lander, RemoteEnv and the SB3 adapter. And what must not be cured: resume=False,
a refused rebuild (the fallback), a NOT_FOUND on a live server."""

import os
import threading
import time
import unittest

import grpc
import numpy as np

import lander_client as lc
from lander_client import _session
from lander_client import lander_pb2 as pb
from lander_test_server import CuttableProxy, Replica, address_list

SERVER_FLAGS = ("--log-level", "warn", "--grace-period", "10")
REPLICAS = []


def setUpModule():
    REPLICAS.extend(Replica(*SERVER_FLAGS) for _ in range(2))


def tearDownModule():
    for replica in REPLICAS:
        replica.stop()


def holders():
    """The replicas where envs are live (the test's vectors are the only ones)."""
    return [r for r in REPLICAS if r.server.metric("lander_envs_live") > 0]


def holder():
    live = holders()
    assert len(live) == 1, f"envs live on {len(live)} replicas"
    return live[0]


def kill_holder():
    """kill -9 of every replica holding envs, then a restart on the same address."""
    live = holders()
    assert live, "no replica holds envs"
    for replica in live:
        replica.kill()
    for replica in live:
        replica.restart()


def actions_for(envs, rng):
    n = envs.num_envs
    if envs.continuous:
        return rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    return rng.integers(0, 4, n)


def trajectory(envs, steps, faults=()):
    """Everything `envs` (a RemoteVectorEnv) returns over `steps` steps from reset(seed=7)
    with seeded random actions, calling faults[t]() before step t."""
    rng = np.random.default_rng(3)
    obs, _ = envs.reset(seed=7)
    out = [obs]
    faults = dict(faults)
    for t in range(steps):
        if t in faults:
            faults[t]()
        obs, rewards, terminated, truncated, infos = envs.step(actions_for(envs, rng))
        out += [obs, rewards, terminated, truncated]
        if infos:
            out += [infos["_final_obs"], np.stack(infos["final_obs"][infos["_final_obs"]])]
        done = terminated | truncated
        if envs.autoreset_mode is lc.AutoresetMode.DISABLED and done.any():
            out.append(envs.reset(options={"reset_mask": done})[0])
    return out


def assert_same(test, got, want):
    test.assertEqual(len(got), len(want))
    for i, (a, b) in enumerate(zip(got, want)):
        test.assertEqual(a.dtype, b.dtype, f"item {i}")
        np.testing.assert_array_equal(a, b, err_msg=f"item {i}")


class RebuildTest(unittest.TestCase):
    """Kills (-9) of the replica holding the envs at chosen steps: right after the reset,
    mid-episode, and just after every env's episode hit the 30-step limit (a NEXT_STEP
    autoreset pending); the envs come back on the other replica or the restarted one."""

    FAULTS = {0: kill_holder, 17: kill_holder, 30: kill_holder, 31: kill_holder,
              52: kill_holder}

    def check(self, steps=70, **kwargs):
        kwargs.setdefault("max_episode_steps", 30)
        with lc.RemoteVectorEnv(5, REPLICAS[0].address, client_id="reference",
                                **kwargs) as envs:
            want = trajectory(envs, steps)
        with lc.RemoteVectorEnv(5, address_list(REPLICAS), client_id="resumed",
                                **kwargs) as envs:
            got = trajectory(envs, steps, self.FAULTS)
            self.assertEqual(envs.stats.rebuilds, len(self.FAULTS) * kwargs.get("streams", 1))
            self.assertEqual(envs.stats.rebuild_failures, 0)
            self.assertGreater(envs.stats.replayed_steps, 0)
            self.assertGreater(envs.stats.rebuild_seconds, 0)
        assert_same(self, got, want)

    def test_next_step_unary(self):
        self.check()

    def test_next_step_session(self):
        self.check(step_transport="session")

    def test_same_step_unary(self):
        self.check(autoreset_mode="SAME_STEP")

    def test_same_step_session_two_streams(self):
        self.check(autoreset_mode="SAME_STEP", step_transport="session", streams=2)

    def test_disabled_with_reset_masks(self):
        self.check(autoreset_mode="DISABLED", max_episode_steps=None, steps=120)

    def test_continuous_with_wind(self):
        self.check(continuous=True, enable_wind=True)

    def test_fault_before_the_first_reset(self):
        with lc.RemoteVectorEnv(2, REPLICAS[0].address, client_id="reference") as envs:
            want = trajectory(envs, 5)
        with lc.RemoteVectorEnv(2, address_list(REPLICAS), client_id="fresh") as envs:
            kill_holder()  # no episode yet: the vector is made afresh, then reset
            got = trajectory(envs, 5)
            self.assertEqual(envs.stats.rebuilds, 1)
            self.assertEqual(envs.stats.replayed_steps, 0)
        assert_same(self, got, want)


class RestartTest(unittest.TestCase):
    """One replica, killed and restarted on its address before the next call: the unary
    Step reaches the new process, which knows no such vector (NOT_FOUND), and the session
    that made the vector has ended: a rebuild, not an error."""

    def test_restart_on_the_same_address(self):
        replica = REPLICAS[0]
        with lc.RemoteVectorEnv(3, replica.address, client_id="reference") as envs:
            want = trajectory(envs, 40)

        def restart():
            replica.kill()
            replica.restart()

        with lc.RemoteVectorEnv(3, replica.address, client_id="restart") as envs:
            got = trajectory(envs, 40, {10: restart, 25: restart})
            self.assertEqual(envs.stats.rebuilds, 2)
        assert_same(self, got, want)


class NetworkCutTest(unittest.TestCase):
    """Every connection to the server reset while it keeps running: the streams break, the
    envs are rebuilt on the same server through a new connection."""

    def test_connections_reset(self):
        proxy = CuttableProxy(REPLICAS[1].address)
        try:
            for transport in ("unary", "session"):
                with lc.RemoteVectorEnv(3, REPLICAS[1].address, client_id="reference") as envs:
                    want = trajectory(envs, 40)
                with lc.RemoteVectorEnv(3, proxy.address, client_id="cut",
                                        step_transport=transport) as envs:
                    got = trajectory(envs, 40, {8: proxy.cut, 30: proxy.cut})
                    self.assertEqual(envs.stats.rebuilds, 2, transport)
                assert_same(self, got, want)
        finally:
            proxy.close()


class BlackholeTest(unittest.TestCase):
    """Every connection to the server goes silent without a reset (a blackhole, a frozen
    host): no call may wait forever. The awaited reply's deadline (step_timeout) breaks the
    stream and the envs are rebuilt over a new connection, or, with resume off, the call
    raises DeadlineExceededError."""

    def tearDown(self):
        # The silenced sessions' vectors outlive the proxy on REPLICAS[1] for the grace
        # period; the next tests count the replicas holding envs.
        self.assertEqual(REPLICAS[1].server.wait_metric("lander_envs_live", 0, timeout=60), 0,
                         "silenced vectors were never reclaimed")

    def test_a_silent_connection_is_cured_after_step_timeout(self):
        proxy = CuttableProxy(REPLICAS[1].address)
        try:
            with lc.RemoteVectorEnv(3, REPLICAS[1].address, client_id="reference") as envs:
                want = trajectory(envs, 30)
            for transport in ("session", "unary"):
                start = time.monotonic()
                with lc.RemoteVectorEnv(3, proxy.address, client_id="silent",
                                        step_transport=transport, step_timeout=1.0) as envs:
                    got = trajectory(envs, 30, {8: proxy.stall})
                    self.assertEqual(envs.stats.rebuilds, 1, transport)
                self.assertLess(time.monotonic() - start, 20, transport)
                assert_same(self, got, want)
        finally:
            proxy.close()

    def test_resume_off_raises_deadline_exceeded(self):
        proxy = CuttableProxy(REPLICAS[1].address)
        try:
            for transport in ("session", "unary"):
                with lc.RemoteVectorEnv(2, proxy.address, client_id="silent-off",
                                        step_transport=transport, step_timeout=1.0,
                                        resume=False) as envs:
                    envs.reset(seed=1)
                    proxy.stall()
                    start = time.monotonic()
                    with self.assertRaises(lc.DeadlineExceededError, msg=transport):
                        envs.step([0, 1])
                    self.assertLess(time.monotonic() - start, 5, transport)
        finally:
            proxy.close()


class _Overdue:
    """A stand-in session whose reply is overdue until the watchdog expires it."""

    def __init__(self, due):
        self.due = due
        self.expired = threading.Event()

    def overdue(self, now):
        return self.due and not self.expired.is_set()

    def expire(self, now):
        self.expired.set()


class WatchdogForkTest(unittest.TestCase):
    """A process forked after its parent's watchdog thread started (multiprocessing's fork
    start method, a forking server) still gets its own: the child's reply timeouts fire."""

    def test_the_child_of_a_fork_has_a_watchdog(self):
        parent_session = _Overdue(due=False)
        _session._WATCHDOG.watch(parent_session)  # the parent's thread is running
        pid = os.fork()
        if pid == 0:  # the child: only Python-level work, then _exit
            child_session = _Overdue(due=True)
            _session._WATCHDOG.watch(child_session)
            os._exit(0 if child_session.expired.wait(timeout=5) else 1)
        _, status = os.waitpid(pid, 0)
        self.assertEqual(os.waitstatus_to_exitcode(status), 0,
                         "the child's overdue session was never expired")


class DrainTest(unittest.TestCase):
    """SIGTERM: the server drains, says so in band, and the envs move before it exits."""

    def test_envs_move_off_a_draining_server(self):
        import threading
        with lc.RemoteVectorEnv(4, REPLICAS[0].address, client_id="reference") as envs:
            want = trajectory(envs, 200)
        exits = []

        def drain():
            replica = holder()
            thread = threading.Thread(target=lambda: exits.append(replica.terminate()))
            thread.start()
            threads.append((thread, replica))
            replica.server.wait_metric("lander_draining", 1)  # the next reply says so

        threads = []
        for transport in ("unary", "session"):
            exits.clear()
            with lc.RemoteVectorEnv(4, address_list(REPLICAS), client_id="drained",
                                    step_transport=transport) as envs:
                got = trajectory(envs, 200, {20: drain})
                thread, replica = threads.pop()
                thread.join()
                replica.restart()
                self.assertEqual(exits, [0])
                self.assertEqual(envs.stats.drains, 1, f"{transport} {envs.stats}")
                self.assertEqual(envs.stats.rebuild_failures, 0)
            assert_same(self, got, want)


class AdaptersTest(unittest.TestCase):

    def test_sb3_adapter(self):
        def run(venv, faults=()):
            rng = np.random.default_rng(5)
            venv.seed(11)
            out = [venv.reset()]
            for t in range(80):
                if t in dict(faults):
                    dict(faults)[t]()
                obs, rewards, dones, infos = venv.step(rng.integers(0, 4, venv.num_envs))
                out += [obs, rewards, dones,
                        np.array([info["TimeLimit.truncated"] for info in infos])]
                out += [info["terminal_observation"] for info in infos
                        if "terminal_observation" in info]
            return out

        with lc.make_sb3_vec_env(4, REPLICAS[0].address, client_id="reference",
                                 max_episode_steps=25) as venv:
            want = run(venv)
        with lc.make_sb3_vec_env(4, address_list(REPLICAS), client_id="sb3",
                                 max_episode_steps=25) as venv:
            got = run(venv, {10: kill_holder, 25: kill_holder, 60: kill_holder})
            self.assertEqual(venv.stats.rebuilds, 3)
        assert_same(self, got, want)

    def test_remote_env(self):
        def run(env, faults=()):
            rng = np.random.default_rng(9)
            out = [env.reset(seed=4)[0]]
            for t in range(60):
                if t in dict(faults):
                    dict(faults)[t]()
                obs, reward, terminated, truncated, _ = env.step(int(rng.integers(0, 4)))
                out += [obs, np.float64(reward), np.bool_(terminated), np.bool_(truncated)]
                if terminated or truncated:
                    out.append(env.reset()[0])
            return out

        with lc.RemoteEnv(REPLICAS[0].address, client_id="reference",
                          max_episode_steps=20) as env:
            want = run(env)
        with lc.RemoteEnv(address_list(REPLICAS), client_id="single",
                          max_episode_steps=20) as env:
            got = run(env, {5: kill_holder, 20: kill_holder, 41: kill_holder})
            self.assertEqual(env.stats.rebuilds, 3)
        assert_same(self, got, want)


class NotCuredTest(unittest.TestCase):
    """What resumption must leave as it was."""

    def test_resume_off_surfaces_the_fault(self):
        with lc.RemoteVectorEnv(2, address_list(REPLICAS), client_id="off",
                                resume=False) as envs:
            envs.reset(seed=1)
            envs.step([0, 1])
            kill_holder()
            with self.assertRaises(lc.LanderError) as raised:
                envs.step([0, 1])
            # As before issue 17: no server (UNAVAILABLE) or the new one knows no such vector.
            self.assertIn(raised.exception.code, (grpc.StatusCode.UNAVAILABLE,
                                                  grpc.StatusCode.NOT_FOUND))
            self.assertEqual(envs.stats, type(envs.stats)())  # nothing counted

    def test_refused_rebuild_falls_back(self):
        with lc.RemoteVectorEnv(2, address_list(REPLICAS), client_id="refused",
                                step_transport="session") as envs:
            envs.reset(seed=1)
            for _ in range(5):
                envs.step([0, 1])
            # What the client claims to have seen is not what a replay reaches (as on
            # another build or CPU): the server refuses the rebuild.
            entries = envs._journal.resume_entries

            def tampered(offset, count):
                found = entries(offset, count)
                found[1].expected_observation[0] += 0.25
                return found

            envs._journal.resume_entries = tampered
            kill_holder()
            with self.assertLogs("lander_client", "WARNING") as logs:
                with self.assertRaises(lc.UnavailableError) as raised:
                    envs.step([0, 1])
            self.assertIn("FAILED_PRECONDITION", str(raised.exception))
            self.assertIn("could not rebuild", logs.output[0])
            self.assertEqual(envs.stats.rebuild_failures, 1)
            self.assertEqual(envs.stats.rebuilds, 0)
            with self.assertRaises(lc.UnavailableError):  # as today: the envs are gone
                envs.step([0, 1])
            self.assertEqual(envs.stats.rebuild_failures, 1)

    def test_not_found_on_a_live_server_is_the_callers_error(self):
        with lc.RemoteVectorEnv(2, address_list(REPLICAS), client_id="closed") as envs:
            envs.reset(seed=1)
            part = envs._parts[0]
            part.session.call(pb.SessionRequest(close=pb.CloseRequest(
                vector_id=part.vector_id)))
            with self.assertRaises(lc.NotFoundError):
                envs.step([0, 1])
            self.assertEqual(envs.stats.rebuilds, 0)

    def test_invalid_actions_still_refused(self):
        with lc.RemoteVectorEnv(2, address_list(REPLICAS), client_id="invalid") as envs:
            envs.reset(seed=1)
            with self.assertRaises(lc.InvalidArgumentError):
                envs.step([0, 9])
            envs.step([0, 1])  # still usable, nothing rebuilt
            self.assertEqual(envs.stats.rebuilds, 0)


class RoundRobinTest(unittest.TestCase):
    """round_robin spreads calls over the replicas; a session's vectors live on one of them."""

    def test_steps_ride_the_stream_and_match_a_single_server(self):
        with lc.RemoteVectorEnv(4, address_list(REPLICAS), round_robin=True, streams=2,
                                client_id="rr") as envs, \
                lc.RemoteVectorEnv(4, REPLICAS[0].address, client_id="rr-twin") as twin:
            self.assertEqual(envs.step_transport, "session")
            rng = np.random.default_rng(3)
            obs, _ = envs.reset(seed=11)
            twin_obs, _ = twin.reset(seed=11)
            np.testing.assert_array_equal(obs, twin_obs)
            for _ in range(300):  # unary steps would meet NOT_FOUND on the other replica
                actions = actions_for(envs, rng)
                got, want = envs.step(actions), twin.step(actions)
                for a, b in zip(got[:4], want[:4]):
                    np.testing.assert_array_equal(a, b)

    def test_unary_steps_with_round_robin_are_refused_at_once(self):
        with self.assertRaises(ValueError) as raised:
            lc.RemoteVectorEnv(2, address_list(REPLICAS), round_robin=True,
                               step_transport="unary")
        self.assertIn("step_transport='session'", str(raised.exception))


if __name__ == "__main__":
    unittest.main()
