# Copyright 2026 The Lunar Lander Service Authors.
"""Seeds and trajectories: the remote envs seen through lander_client are bit-identical to
the in-process C++ simulator (lander_local_trajectory, a LocalVectorEnv) and to
`lander-sim heuristic`, and follow Gymnasium's recorded LunarLander-v3 episodes within the
tolerances of tests/sim/fidelity_test.cc."""

import json
import os
import subprocess
import unittest

import numpy as np

import lander_client as lc
from lander_test_server import ModuleServer

DATA = os.environ.get("LANDER_TEST_DATA", "../../tests/data")


SERVER = ModuleServer()
setUpModule, tearDownModule = SERVER.start, SERVER.stop


def local_trajectory(num_envs, seed, mode, continuous, actions):
    """The in-process results: a list of (obs, rewards, terminated, truncated, has_final,
    final_obs) for the reset and each step of `actions`."""
    lines = "".join(" ".join(repr(float(v)) if continuous else str(int(v))
                             for v in np.ravel(a)) + "\n" for a in actions)
    out = subprocess.run([os.environ["LANDER_TRAJECTORY_BINARY"], str(num_envs), str(seed), mode,
                          "1" if continuous else "0"], input=lines, capture_output=True,
                         text=True, check=True).stdout
    results = []
    for line in out.splitlines():
        obs, rewards, term, trunc, has_final, final = (f.split() for f in line.split("|"))
        results.append((np.array([np.float32(v) for v in obs]).reshape(num_envs, 8),
                        np.array([float(v) for v in rewards]),
                        np.array([v == "1" for v in term]), np.array([v == "1" for v in trunc]),
                        np.array([v == "1" for v in has_final]),
                        np.array([np.float32(v) for v in final]).reshape(-1, 8)))
    return results


class BitIdentityTest(unittest.TestCase):

    def compare(self, mode, continuous, steps=300, num_envs=6, seed=77, transport="unary"):
        rng = np.random.default_rng(seed)
        if continuous:
            actions = rng.uniform(-1, 1, (steps, num_envs, 2)).astype(np.float32)
        else:
            actions = rng.integers(0, 4, (steps, num_envs))
        local = local_trajectory(num_envs, seed, mode, continuous, actions)
        self.assertEqual(len(local), steps + 1)
        mode_name = {"next": "NEXT_STEP", "same": "SAME_STEP"}[mode]
        finals = 0
        with lc.RemoteVectorEnv(num_envs, SERVER.address, continuous=continuous,
                                autoreset_mode=mode_name, streams=2,
                                step_transport=transport) as envs:
            obs, _ = envs.reset(seed=seed)
            np.testing.assert_array_equal(obs, local[0][0])
            for t in range(steps):
                obs, rewards, terminated, truncated, infos = envs.step(actions[t])
                want_obs, want_rewards, want_term, want_trunc, has_final, final = local[t + 1]
                # Bit for bit: compare the bytes, not approximately.
                self.assertEqual(obs.tobytes(), want_obs.tobytes(), f"step {t + 1}")
                self.assertEqual(rewards.tobytes(), want_rewards.tobytes(), f"step {t + 1}")
                np.testing.assert_array_equal(terminated, want_term)
                np.testing.assert_array_equal(truncated, want_trunc)
                if mode == "same" and has_final.any():
                    finals += 1
                    np.testing.assert_array_equal(infos["_final_obs"], has_final)
                    got = np.stack([infos["final_obs"][i] for i in np.flatnonzero(has_final)])
                    self.assertEqual(got.tobytes(), final.tobytes())
                else:
                    self.assertEqual(infos, {})
        if mode == "same":
            self.assertGreater(finals, 0)  # random landers crash within 300 steps

    def test_discrete_next_step(self):
        self.compare("next", False)

    def test_discrete_same_step(self):
        self.compare("same", False)

    def test_discrete_same_step_on_the_stream(self):
        self.compare("same", False, transport="session")

    def test_continuous_same_step(self):
        self.compare("same", True)


def heuristic_return(env, seed, continuous):
    obs, _ = env.reset(seed=seed)
    total, length = 0.0, 0
    while True:
        action = (lc.heuristic_continuous_actions(obs) if continuous else
                  lc.heuristic_actions(obs))
        obs, reward, terminated, truncated, _ = env.step(action)
        total += reward
        length += 1
        if terminated or truncated:
            return total, length


class HeuristicTest(unittest.TestCase):

    def lander_sim(self, seed, flags=()):
        out = subprocess.run([os.environ["LANDER_SIM_BINARY"], "heuristic", "--seeds",
                              f"{seed}:{seed + 1}", "--threads", "1", "--json", *flags],
                             capture_output=True, text=True, check=True).stdout
        return json.loads(out)

    def test_discrete_heuristic_returns_equal_lander_sim(self):
        # The Python port of the controller and the remote envs together reproduce the
        # in-process episode exactly: same return to the last bit, same length.
        with lc.RemoteEnv(SERVER.address) as env:
            for seed in range(1000, 1005):
                want = self.lander_sim(seed)
                got, length = heuristic_return(env, seed, continuous=False)
                self.assertEqual(got, want["mean"], seed)
                self.assertEqual(length, want["mean_len"], seed)

    def test_continuous_heuristic_returns_match(self):
        # In-process, lander-sim feeds the controller's float64 actions to the env; over the
        # wire actions are float32 (lander.proto), so returns agree closely, not bitwise. The
        # C++ client, which also sends float32, prints the same return to its 0.1 precision.
        with lc.RemoteEnv(SERVER.address, continuous=True) as env:
            for seed in range(1000, 1003):
                got, _ = heuristic_return(env, seed, continuous=True)
                self.assertAlmostEqual(got, self.lander_sim(seed, ["--continuous"])["mean"],
                                       delta=0.05)
                out = subprocess.run(
                    [os.environ["LANDER_CLIENT_BINARY"], "--server", SERVER.address, "play",
                     "--policy", "heuristic", "--continuous", "--seed", str(seed),
                     "--episodes", "1"], capture_output=True, text=True, check=True).stdout
                self.assertIn(f"Test Episode 1, Total Reward: {got:.1f}", out)


class GymnasiumRecordingTest(unittest.TestCase):
    """The bounds tests/sim/fidelity_test.cc locks in for Box2D 2.4.1 against 2.3."""

    def test_recorded_episodes(self):
        cases = 0
        with open(os.path.join(DATA, "lunar_lander_v3_episodes.jsonl")) as f:
            for line in f:
                case = json.loads(line)
                self.check_case(case)
                cases += 1
        self.assertEqual(cases, 40)

    def check_case(self, case):
        options = dict(case["options"])
        episode = case["episodes"][0]  # the seeded one
        label = f"{options} seed {case['seed']} {case['policy']}"
        with lc.RemoteEnv(SERVER.address, **options) as env:
            obs, _ = env.reset(seed=case["seed"])
            want = np.array([float(v) for v in episode["reset_obs"]])
            self.assertLessEqual(np.abs(obs - want).max(), 2.5e-4, label)
            for step in episode["steps"][:10]:
                action = np.array(step["a"], np.float32) if options.get("continuous") else step["a"]
                obs, reward, terminated, truncated, _ = env.step(action)
                want = np.array([float(v) for v in step["obs"]])
                self.assertLessEqual(np.abs(obs - want).max(), 3.5e-5, label)
                self.assertLessEqual(abs(reward - float(step["r"])), 5e-3, label)
                self.assertEqual((terminated, truncated), (step["term"], step["trunc"]), label)
                if terminated or truncated:
                    break


if __name__ == "__main__":
    unittest.main()
