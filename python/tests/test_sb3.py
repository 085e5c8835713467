# Copyright 2026 The Lunar Lander Service Authors.
"""SB3VecEnv against Stable-Baselines3's documented VecEnv contract (SB3 itself is not a
Debian package, so the contract is checked point by point, as DummyVecEnv behaves)."""

import unittest

import numpy as np

import lander_client as lc
from lander_test_server import ModuleServer



SERVER = ModuleServer()
setUpModule, tearDownModule = SERVER.start, SERVER.stop


class SB3ContractTest(unittest.TestCase):

    def tearDown(self):
        self.assertEqual(SERVER.wait_metric("lander_envs_live", 0), 0)

    def test_spaces_seed_and_reset(self):
        with lc.make_sb3_vec_env(4, SERVER.address) as venv, \
                lc.RemoteVectorEnv(4, SERVER.address) as ref:
            self.assertEqual(venv.num_envs, 4)
            self.assertEqual(venv.observation_space.shape, (8,))  # the single env's spaces
            self.assertEqual(venv.action_space.n, 4)
            self.assertEqual(venv.seed(5), [5, 6, 7, 8])
            obs = venv.reset()  # observations only
            self.assertEqual((obs.shape, obs.dtype), ((4, 8), np.float32))
            np.testing.assert_array_equal(obs, ref.reset(seed=5)[0])
            self.assertEqual(venv.reset_infos, [{}] * 4)
            again = venv.reset()  # seeds apply to one reset only
            self.assertFalse(np.array_equal(again, obs))
            seeds = venv.seed()
            self.assertEqual(len(seeds), 4)
            self.assertEqual(seeds[1], seeds[0] + 1)
            venv.set_options({"anything": 1})  # accepted, LunarLander takes no options
            venv.reset()

    def test_step_truncation_infos(self):
        with lc.make_sb3_vec_env(2, SERVER.address, max_episode_steps=3) as venv, \
                lc.RemoteVectorEnv(2, SERVER.address, max_episode_steps=3,
                                   autoreset_mode="DISABLED") as ref:
            venv.seed(1)
            venv.reset()
            ref.reset(seed=1)
            for t in range(1, 4):
                venv.step_async(np.array([0, 2]))
                obs, rewards, dones, infos = venv.step_wait()
                ref_obs, ref_rewards, _, _, _ = ref.step([0, 2])
                self.assertEqual(rewards.dtype, np.float32)
                np.testing.assert_array_equal(rewards, ref_rewards.astype(np.float32))
                self.assertEqual(dones.dtype, np.bool_)
                self.assertIsInstance(infos, list)
                self.assertEqual(len(infos), 2)
                self.assertEqual(list(dones), [t == 3] * 2)
                for info in infos:
                    self.assertEqual(info["TimeLimit.truncated"], t == 3)
                    self.assertEqual("terminal_observation" in info, t == 3)
            for i in range(2):
                np.testing.assert_array_equal(infos[i]["terminal_observation"], ref_obs[i])
                self.assertFalse(np.array_equal(obs[i], ref_obs[i]))  # already the next episode

    def test_termination_is_not_truncation(self):
        with lc.make_sb3_vec_env(2, SERVER.address) as venv:
            venv.seed(20)
            venv.reset()
            for _ in range(400):
                obs, rewards, dones, infos = venv.step(np.zeros(2, np.int64))
                if dones.any():
                    break
            i = int(np.flatnonzero(dones)[0])
            self.assertFalse(infos[i]["TimeLimit.truncated"])
            self.assertEqual(infos[i]["terminal_observation"].shape, (8,))
            self.assertEqual(rewards[i], -100.0)  # a crash

    def test_attributes_methods_images(self):
        with lc.make_sb3_vec_env(4, SERVER.address, render_mode="rgb_array") as venv:
            venv.reset()
            self.assertEqual(venv.get_attr("render_mode"), ["rgb_array"] * 4)
            self.assertEqual(venv.render_mode, "rgb_array")
            self.assertEqual(len(venv.get_attr("observation_space", indices=[1, 3])), 2)
            self.assertEqual(venv.get_attr("action_space", indices=2)[0].n, 4)
            with self.assertRaises(AttributeError):
                venv.get_attr("no_such_attribute")
            with self.assertRaises(AttributeError):
                venv.set_attr("render_mode", None)
            self.assertEqual(venv.env_is_wrapped(object), [False] * 4)
            images = venv.get_images()
            self.assertEqual(len(images), 4)
            self.assertEqual(images[0].shape, (400, 600, 3))
            self.assertEqual(venv.render().shape, (800, 1200, 3))  # tiled 2 x 2
            frames = venv.env_method("render", indices=[0])
            self.assertEqual(len(frames), 1)
            with self.assertRaises(AttributeError):
                venv.env_method("compute_reward")
        with lc.make_sb3_vec_env(2, SERVER.address) as venv:
            self.assertEqual(venv.get_images(), [None, None])
            self.assertIsNone(venv.render())

    def test_needs_same_step(self):
        with lc.RemoteVectorEnv(2, SERVER.address) as envs:
            with self.assertRaises(ValueError):
                envs.to_sb3()
        with lc.RemoteVectorEnv(2, SERVER.address, autoreset_mode="SAME_STEP") as envs:
            venv = envs.to_sb3()
            self.assertEqual(venv.reset().shape, (2, 8))
            venv.close()
            self.assertTrue(envs.closed)


if __name__ == "__main__":
    unittest.main()
