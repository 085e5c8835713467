# Copyright 2026 The Lunar Lander Service Authors.
"""The examples in python/examples run (briefly) against a real lander-server."""

import os
import subprocess
import sys
import unittest

from lander_test_server import ModuleServer

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples")


SERVER = ModuleServer()
setUpModule, tearDownModule = SERVER.start, SERVER.stop


def run(script, *args):
    result = subprocess.run([sys.executable, os.path.join(EXAMPLES, script), "--address",
                             SERVER.address, *args], capture_output=True, text=True, timeout=240)
    if result.returncode != 0:
        raise AssertionError(f"{script} failed ({result.returncode}):\n{result.stderr}")
    return result.stdout


class ExamplesTest(unittest.TestCase):

    def tearDown(self):
        self.assertEqual(SERVER.wait_metric("lander_envs_live", 0), 0)

    def test_random_agent(self):
        out = run("random_agent.py", "--episodes", "2")
        self.assertIn("episode 1: return", out)
        self.assertIn("episode 2: return", out)

    def test_heuristic_agent(self):
        out = run("heuristic_agent.py", "--num-envs", "8", "--episodes", "16")
        self.assertIn("16 episodes", out)
        mean = float(out.split("mean return ")[1].split()[0])
        self.assertGreater(mean, 100.0)  # the controller lands most of the time

    def test_ppo_numpy(self):
        out = run("ppo_numpy.py", "--num-envs", "4", "--steps", "32", "--updates", "5")
        self.assertIn("update    5", out)


if __name__ == "__main__":
    unittest.main()
