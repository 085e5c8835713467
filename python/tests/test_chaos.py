# Copyright 2026 The Lunar Lander Service Authors.
"""The chaos run (issue 17): 3 lander-server replicas on loopback; a loop kills (-9) or
SIGTERMs a random replica and restarts it every 2-5 s, while a 16-env RemoteVectorEnv
(NEXT_STEP, unary steps) and a 16-env SB3 adapter (SAME_STEP, session steps) take 10,000
steps each. Every step's results equal, element by element, those of the same envs stepped
undisturbed on a fourth server in the same loop. Bounded: the loop ends after the steps, the
stepping is paced to span at least MIN_SECONDS so that several faults land, and the chaos
stops with it."""

import random
import threading
import time
import unittest

import numpy as np

import lander_client as lc
from lander_test_server import Replica, address_list

STEPS = 10_000
NUM_ENVS = 16
MIN_SECONDS = 30.0  # about 6-15 faults
MIN_FAULTS = 5
FLAGS = ("--log-level", "error", "--grace-period", "5")


class Chaos:
    """Faults `replicas` one at a time until stop(): every 2-5 s a random replica is killed
    (-9) or SIGTERMed (it drains and exits), then restarted on its address."""

    def __init__(self, replicas, seed):
        self._replicas = replicas
        self._rng = random.Random(seed)
        self._stop = threading.Event()
        self.faults = []  # (kind, replica index)
        self.error = None
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        try:
            while not self._stop.wait(self._rng.uniform(2.0, 5.0)):
                index = self._rng.randrange(len(self._replicas))
                replica = self._replicas[index]
                if self._rng.random() < 0.5:
                    replica.kill()
                    self.faults.append(("kill -9", index))
                else:
                    code = replica.terminate()
                    self.faults.append((f"SIGTERM (exit {code})", index))
                replica.restart()
        except BaseException as error:  # reported by the test
            self.error = error

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=60)


def same(test, step, name, got, want):
    np.testing.assert_array_equal(got, want, err_msg=f"step {step}: {name}")
    test.assertEqual(np.asarray(got).dtype, np.asarray(want).dtype, f"step {step}: {name}")


class ChaosTest(unittest.TestCase):

    def setUp(self):
        self.replicas = [Replica(*FLAGS) for _ in range(3)]
        self.reference = Replica(*FLAGS)

    def tearDown(self):
        for replica in self.replicas + [self.reference]:
            replica.stop()

    def test_trajectories_survive_kills_and_drains(self):
        target = address_list(self.replicas)
        ref_vec = lc.RemoteVectorEnv(NUM_ENVS, self.reference.address, client_id="ref-vec")
        vec = lc.RemoteVectorEnv(NUM_ENVS, target, client_id="chaos-vec")
        ref_sb3 = lc.make_sb3_vec_env(NUM_ENVS, self.reference.address, client_id="ref-sb3",
                                      step_transport="session")
        sb3 = lc.make_sb3_vec_env(NUM_ENVS, target, client_id="chaos-sb3",
                                  step_transport="session")
        rng = np.random.default_rng(17)
        with ref_vec, vec, ref_sb3, sb3:
            same(self, -1, "reset", vec.reset(seed=100)[0], ref_vec.reset(seed=100)[0])
            sb3.seed(200)
            ref_sb3.seed(200)
            same(self, -1, "sb3 reset", sb3.reset(), ref_sb3.reset())
            chaos = Chaos(self.replicas, seed=17)
            began = time.monotonic()
            try:
                for t in range(STEPS):
                    self.step_both(t, vec, ref_vec, sb3, ref_sb3, rng)
                    ahead = began + MIN_SECONDS * (t + 1) / STEPS - time.monotonic()
                    if ahead > 0:
                        time.sleep(ahead)
            finally:
                chaos.stop()
            print(f"\nchaos: {len(chaos.faults)} faults in {time.monotonic() - began:.1f} s "
                  f"({', '.join(kind for kind, _ in chaos.faults)}); vector {vec.stats}; "
                  f"sb3 {sb3.stats}")
            self.assertIsNone(chaos.error)
            self.assertGreaterEqual(len(chaos.faults), MIN_FAULTS)
            for envs in (vec, sb3):
                self.assertGreater(envs.stats.rebuilds, 0)
                self.assertEqual(envs.stats.rebuild_failures, 0)

    def step_both(self, t, vec, ref_vec, sb3, ref_sb3, rng):
        actions = rng.integers(0, 4, NUM_ENVS)
        got, want = vec.step(actions), ref_vec.step(actions)
        for name, a, b in zip(("obs", "rewards", "terminated", "truncated"), got, want):
            same(self, t, name, a, b)
        actions = rng.integers(0, 4, NUM_ENVS)
        sb3.step_async(actions)
        ref_sb3.step_async(actions)
        got, want = sb3.step_wait(), ref_sb3.step_wait()
        for name, a, b in zip(("sb3 obs", "sb3 rewards", "sb3 dones"), got, want):
            same(self, t, name, a, b)
        self.assertEqual(len(got[3]), len(want[3]))
        for i, (a, b) in enumerate(zip(got[3], want[3])):
            self.assertEqual(a.keys(), b.keys(), f"step {t} env {i}")
            self.assertEqual(a["TimeLimit.truncated"], b["TimeLimit.truncated"])
            if "terminal_observation" in b:
                same(self, t, f"sb3 terminal_observation {i}", a["terminal_observation"],
                     b["terminal_observation"])


if __name__ == "__main__":
    unittest.main()
