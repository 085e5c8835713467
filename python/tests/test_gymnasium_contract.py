# Copyright 2026 The Lunar Lander Service Authors.
"""Gymnasium's env checker (gymnasium.utils.env_checker.check_env, 1.x) and SB3's check_env,
property by property, against a real lander-server. Neither library is a Debian package, so
each assertion here restates one of their checks; docs/python.md records what the real
checkers printed when run by hand. With Gymnasium absent the envs carry the same attributes
(np_random, np_random_seed, spec, metadata) from lander_client's fallback base."""

import copy
import importlib
import inspect
import unittest

import numpy as np

import lander_client as lc
from lander_client import registration
from lander_test_server import ModuleServer

SERVER = ModuleServer()
setUpModule, tearDownModule = SERVER.start, SERVER.stop


def pcg64_state(seed):
    """The generator state gymnasium.utils.seeding.np_random(seed) makes."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed))).bit_generator.state


def load(entry_point):
    """What gymnasium.envs.registration.load_env_creator does with "module:attr"."""
    module, attr = entry_point.split(":")
    return getattr(importlib.import_module(module), attr)


class CheckerPropertiesTest(unittest.TestCase):
    """The checks of check_env, in its order, for both action spaces."""

    def each_env(self, **kwargs):
        for continuous in (False, True):
            with self.subTest(continuous=continuous):
                yield lc.RemoteEnv(SERVER.address, continuous=continuous, **kwargs)

    def test_spaces(self):
        for env in self.each_env():
            with env:
                box = env.observation_space
                self.assertEqual((box.shape, box.dtype), ((8,), np.float32))
                # check_space_limit warns on infinite bounds.
                self.assertTrue(np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high)))
                if env.continuous:
                    # Gymnasium and SB3 warn unless the action box is symmetric in [-1, 1].
                    act = env.action_space
                    self.assertEqual((act.shape, act.dtype), ((2,), np.float32))
                    np.testing.assert_array_equal(act.low, [-1, -1])
                    np.testing.assert_array_equal(act.high, [1, 1])
                else:
                    self.assertEqual((env.action_space.n, env.action_space.start), (4, 0))

    def test_space_seeding_is_reproducible(self):
        for env in self.each_env():
            with env:
                for space in (env.action_space, env.observation_space):
                    space.seed(7)
                    first = [space.sample() for _ in range(5)]
                    space.seed(7)
                    again = [space.sample() for _ in range(5)]
                    for a, b in zip(first, again):
                        np.testing.assert_array_equal(a, b)
                        self.assertTrue(space.contains(a))
                        self.assertEqual(np.asarray(a).dtype, space.dtype)

    def test_no_deprecated_api(self):
        with lc.RemoteEnv(SERVER.address) as env:
            self.assertFalse(callable(getattr(env, "seed", None)))  # check_seed_deprecation
            params = inspect.signature(env.reset).parameters
            self.assertNotIn("return_info", params)
            self.assertIsNone(params["seed"].default)
            self.assertIn("options", params)
            self.assertIs(env.unwrapped, env)

    def test_reset_return_type(self):
        for env in self.each_env():
            with env:
                result = env.reset()
                self.assertIsInstance(result, tuple)
                self.assertEqual(len(result), 2)
                obs, info = result
                self.assertIsInstance(obs, np.ndarray)
                self.assertEqual((obs.shape, obs.dtype), ((8,), np.float32))
                self.assertTrue(env.observation_space.contains(obs))
                self.assertIsInstance(info, dict)
                env.reset(options={})

    def test_reset_seeds_np_random_reproducibly(self):
        """check_reset_seed_determinism, with the spec's nondeterministic=False."""
        for env in self.each_env():
            with env:
                obs_1, _ = env.reset(seed=123)
                self.assertIsNotNone(env.unwrapped._np_random)
                rng_1 = copy.deepcopy(env.unwrapped._np_random)
                self.assertEqual(rng_1.bit_generator.state, pcg64_state(123))
                self.assertEqual(env.np_random_seed, 123)
                obs_2, _ = env.reset()
                # reset() without a seed keeps the generator (and draws nothing from it).
                self.assertEqual(env.unwrapped._np_random.bit_generator.state, pcg64_state(123))
                obs_3, _ = env.reset(seed=123)
                rng_3 = copy.deepcopy(env.unwrapped._np_random)
                obs_4, _ = env.reset()
                for obs in (obs_1, obs_2, obs_3, obs_4):
                    self.assertTrue(env.observation_space.contains(obs))
                np.testing.assert_array_equal(obs_1, obs_3)  # exactly: no "similar" warning
                np.testing.assert_array_equal(obs_2, obs_4)
                self.assertFalse(np.array_equal(obs_1, obs_2))
                self.assertEqual(rng_1.bit_generator.state, rng_3.bit_generator.state)
                env.reset(seed=456)
                self.assertNotEqual(env.unwrapped._np_random.bit_generator.state,
                                    rng_1.bit_generator.state)

    def test_refused_seed_leaves_np_random(self):
        with lc.RemoteEnv(SERVER.address) as env:
            env.reset(seed=5)
            with self.assertRaises(lc.InvalidArgumentError):
                env.reset(seed=-1)
            self.assertEqual(env.np_random.bit_generator.state, pcg64_state(5))

    def test_step_return_types_and_determinism(self):
        """env_step_passive_checker and check_step_determinism."""
        for env in self.each_env():
            with env:
                env.action_space.seed(123)
                action = env.action_space.sample()
                env.reset(seed=123)
                first = env.step(action)
                rng = env.unwrapped._np_random
                seeded = copy.deepcopy(rng)
                env.reset(seed=123)
                second = env.step(action)
                self.assertEqual(rng.bit_generator.state, seeded.bit_generator.state)
                for result in (first, second):
                    self.assertEqual(len(result), 5)
                    obs, reward, terminated, truncated, info = result
                    self.assertEqual((obs.shape, obs.dtype), ((8,), np.float32))
                    self.assertTrue(env.observation_space.contains(obs))
                    self.assertIs(type(reward), float)
                    self.assertTrue(np.isfinite(reward))
                    self.assertIs(type(terminated), bool)
                    self.assertIs(truncated, False)
                    self.assertIsInstance(info, dict)
                np.testing.assert_array_equal(first[0], second[0])
                self.assertEqual(first[1:], second[1:])

    def test_render_modes_and_metadata(self):
        """env_render_passive_checker, for every mode in metadata["render_modes"]."""
        with lc.RemoteEnv(SERVER.address) as env:
            modes = env.metadata["render_modes"]
            self.assertIsInstance(modes, list)
            self.assertTrue(modes and all(isinstance(m, str) for m in modes))
            fps = env.metadata["render_fps"]
            self.assertTrue(np.issubdtype(type(fps), np.integer) and fps > 0)
            self.assertIsNone(env.render_mode)
        for mode in modes:
            with lc.RemoteEnv(SERVER.address, render_mode=mode) as env:
                self.assertIn(env.render_mode, env.metadata["render_modes"])
                env.reset(seed=1)
                frame = env.render()
                self.assertIsInstance(frame, np.ndarray)
                self.assertEqual((frame.shape, frame.dtype), ((400, 600, 3), np.uint8))
                self.assertGreater(len(np.unique(frame.reshape(-1, 3), axis=0)), 2)

    def test_close_twice(self):
        env = lc.RemoteEnv(SERVER.address)
        env.close()
        env.close()
        self.assertTrue(env.closed)

    def test_sb3_dummy_vec_env_loop(self):
        """SB3's _check_nan steps the env in a DummyVecEnv with random actions, resetting it
        itself when an episode ends; RemoteEnv's autoreset is off, so that must work."""
        with lc.RemoteEnv(SERVER.address, max_episode_steps=3) as env:
            env.reset(seed=0)
            for _ in range(10):
                obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
                self.assertFalse(np.any(np.isnan(obs)) or np.isnan(reward))
                if terminated or truncated:
                    env.reset()


class RegistrationTest(unittest.TestCase):
    """What gymnasium.register receives, and that its entry points make working envs when
    called as gymnasium.make and make_vec call them."""

    def test_register_arguments(self):
        self.assertEqual(set(registration.ENV_NAMES), {"LunarLander-v3", "LunarLanderContinuous-v3"})
        for name, continuous in registration.ENV_NAMES.items():
            args = registration.register_arguments(name)
            self.assertEqual(args["id"], "lander_client/" + name)
            self.assertEqual(args["max_episode_steps"], 1000)
            self.assertIs(args["nondeterministic"], False)
            self.assertEqual(args["kwargs"], {"continuous": continuous})
            self.assertIs(load(args["entry_point"]), lc.RemoteEnv)
            self.assertIs(load(args["vector_entry_point"]), lc.RemoteVectorEnv)

    def test_entry_point_as_make_calls_it(self):
        args = registration.register_arguments("LunarLanderContinuous-v3")
        kwargs = dict(args["kwargs"], address=SERVER.address, render_mode="rgb_array")
        with load(args["entry_point"])(**kwargs) as env:
            self.assertEqual(env.max_episode_steps, args["max_episode_steps"])
            self.assertEqual(env.action_space.shape, (2,))
            env.reset(seed=3)
            env.step(env.action_space.sample())
            self.assertEqual(env.render().shape, (400, 600, 3))

    def test_vector_entry_point_as_make_vec_calls_it(self):
        for name, continuous in registration.ENV_NAMES.items():
            args = registration.register_arguments(name)
            # make_vec: env_creator(num_envs=n, **spec.kwargs, **kwargs, max_episode_steps=...)
            kwargs = dict(args["kwargs"], address=SERVER.address,
                          max_episode_steps=args["max_episode_steps"], autoreset_mode="SameStep")
            with load(args["vector_entry_point"])(num_envs=3, **kwargs) as envs:
                self.assertEqual((envs.num_envs, envs.continuous), (3, continuous))
                self.assertEqual(envs.max_episode_steps, 1000)
                self.assertEqual(envs.metadata["autoreset_mode"], lc.AutoresetMode.SAME_STEP)
                obs, _ = envs.reset(seed=1)
                self.assertTrue(envs.observation_space.contains(obs))
                envs.step(envs.action_space.sample())

    def test_make_accepts_the_namespaced_ids(self):
        for env_id in ("lander_client/LunarLander-v3", "lander_client:lander_client/LunarLander-v3",
                       "LunarLander-v3"):
            with lc.make(env_id, SERVER.address) as env:
                self.assertFalse(env.continuous)
        with self.assertRaises(ValueError) as caught:
            lc.make("CartPole-v1", SERVER.address)
        self.assertIn("lander_client/<name>", str(caught.exception))

    def test_registers_nothing_without_gymnasium(self):
        self.assertFalse(lc.HAVE_GYMNASIUM)
        self.assertEqual(registration.register_envs(), [])
        with lc.RemoteEnv(SERVER.address) as env:
            self.assertIsNone(env.spec)


class VectorCoherenceTest(unittest.TestCase):
    """The VectorEnv attributes Gymnasium's vector wrappers read and forward."""

    def test_attributes_and_np_random(self):
        with lc.RemoteVectorEnv(4, SERVER.address) as envs:
            self.assertEqual(envs.observation_space, lc.spaces.batch_space(
                envs.single_observation_space, 4))
            self.assertEqual(envs.action_space, lc.spaces.batch_space(envs.single_action_space, 4))
            self.assertEqual(envs.observation_space.shape, (4, 8))
            self.assertIs(envs.unwrapped, envs)
            self.assertIsNone(envs.render_mode)
            self.assertIsInstance(envs.metadata["autoreset_mode"], lc.AutoresetMode)
            envs.reset(seed=9)
            self.assertEqual(envs.np_random.bit_generator.state, pcg64_state(9))
            self.assertEqual(envs.np_random_seed, 9)
            envs.reset(seed=[1, 2, 3, 4])  # per-env seeds seed the server only
            self.assertEqual(envs.np_random.bit_generator.state, pcg64_state(9))
            obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())
            self.assertEqual((obs.dtype, rewards.dtype, terminated.dtype, truncated.dtype),
                             (np.float32, np.float64, np.bool_, np.bool_))
            self.assertEqual(rewards.shape, (4,))
            self.assertIsInstance(infos, dict)


if __name__ == "__main__":
    unittest.main()
