# Copyright 2026 The Lunar Lander Service Authors.
"""RemoteVectorEnv's Gymnasium VectorEnv contract against a real lander-server: spaces,
shapes and dtypes, seeds, the three autoreset modes step by step, reset masks, final
observations and infos, several streams, pipelining, render, a vector of 256."""

import math
import unittest

import numpy as np

import lander_client as lc
from lander_test_server import ModuleServer



SERVER = ModuleServer()
setUpModule, tearDownModule = SERVER.start, SERVER.stop


def make(num_envs, **kwargs):
    return lc.RemoteVectorEnv(num_envs, SERVER.address, client_id="vector-test", **kwargs)


def hover_actions(obs):
    """Keeps the lander in the air: the heuristic aiming at a fixed height of 1.0."""
    s = obs.astype(np.float64)
    angle_targ = np.clip(s[:, 0] * 0.5 + s[:, 2], -0.4, 0.4)
    angle_todo = (angle_targ - s[:, 4]) * 0.5 - s[:, 5]
    hover_todo = (1.0 - s[:, 1]) * 0.5 - s[:, 3] * 0.5
    return np.select([(hover_todo > np.abs(angle_todo)) & (hover_todo > 0.05),
                      angle_todo < -0.05, angle_todo > 0.05], [2, 3, 1], 0)


class SpacesTest(unittest.TestCase):

    def test_discrete_spaces_and_metadata(self):
        with make(5) as envs:
            self.assertEqual(envs.num_envs, 5)
            obs_space = envs.single_observation_space
            self.assertEqual(obs_space.shape, (8,))
            self.assertEqual(obs_space.dtype, np.float32)
            v3_high = np.array([2.5, 2.5, 10, 10, 2 * math.pi, 10, 1, 1], np.float32)
            np.testing.assert_array_equal(obs_space.high, v3_high)
            np.testing.assert_array_equal(obs_space.low, np.array(
                [-2.5, -2.5, -10, -10, -2 * math.pi, -10, -0.0, -0.0], np.float32))
            self.assertIsInstance(envs.single_action_space, lc.spaces.Discrete)
            self.assertEqual(envs.single_action_space.n, 4)
            self.assertEqual(envs.observation_space.shape, (5, 8))
            np.testing.assert_array_equal(envs.observation_space.high, np.tile(v3_high, (5, 1)))
            self.assertIsInstance(envs.action_space, lc.spaces.MultiDiscrete)
            np.testing.assert_array_equal(envs.action_space.nvec, [4] * 5)
            self.assertIs(envs.metadata["autoreset_mode"], lc.AutoresetMode.NEXT_STEP)
            self.assertEqual(envs.metadata["render_fps"], 50)
            self.assertEqual(envs.max_episode_steps, 1000)
            self.assertTrue(envs.action_space.contains(envs.action_space.sample()))

    def test_continuous_spaces(self):
        with make(3, continuous=True) as envs:
            self.assertIsInstance(envs.single_action_space, lc.spaces.Box)
            self.assertEqual(envs.single_action_space.shape, (2,))
            np.testing.assert_array_equal(envs.single_action_space.low, [-1, -1])
            np.testing.assert_array_equal(envs.single_action_space.high, [1, 1])
            self.assertEqual(envs.action_space.shape, (3, 2))
            self.assertEqual(envs.action_space.dtype, np.float32)

    def test_autoreset_mode_by_name_and_value(self):
        for given in ("SAME_STEP", "SameStep", lc.AutoresetMode.SAME_STEP):
            with make(1, autoreset_mode=given) as envs:
                self.assertIs(envs.metadata["autoreset_mode"], lc.AutoresetMode.SAME_STEP)
        with self.assertRaises(ValueError):
            make(1, autoreset_mode="sometimes")

    def test_make_vec_names(self):
        with lc.make_vec("LunarLanderContinuous-v3", num_envs=2, address=SERVER.address) as envs:
            self.assertTrue(envs.continuous)
        with self.assertRaises(ValueError):
            lc.make_vec("CartPole-v1", num_envs=2, address=SERVER.address)
        # gymnasium.make_vec's own arguments, as a user swapping it in passes them.
        with lc.make_vec("LunarLander-v3", num_envs=2, vectorization_mode="sync",
                         vector_kwargs={"autoreset_mode": lc.AutoresetMode.SAME_STEP},
                         address=SERVER.address, enable_wind=True) as envs:
            self.assertIs(envs.autoreset_mode, lc.AutoresetMode.SAME_STEP)
            envs.reset(seed=0)
        with self.assertRaises(ValueError):
            lc.make_vec("LunarLander-v3", 2, wrappers=[object], address=SERVER.address)


class ResetStepTest(unittest.TestCase):

    def test_shapes_and_dtypes(self):
        with make(6) as envs:
            obs, infos = envs.reset(seed=11)
            self.assertEqual((obs.shape, obs.dtype), ((6, 8), np.float32))
            self.assertEqual(infos, {})
            self.assertTrue(obs.flags.writeable)
            obs2, rewards, terminated, truncated, infos = envs.step(np.zeros(6, np.int64))
            self.assertEqual((obs2.shape, obs2.dtype), ((6, 8), np.float32))
            self.assertEqual((rewards.shape, rewards.dtype), ((6,), np.float64))
            self.assertEqual((terminated.shape, terminated.dtype), ((6,), np.bool_))
            self.assertEqual((truncated.shape, truncated.dtype), ((6,), np.bool_))
            self.assertEqual(infos, {})
            self.assertFalse(np.array_equal(obs, obs2))  # the landers fall
            # Actions as a list, as int32, as integral floats: all accepted.
            envs.step([1, 2, 3, 0, 1, 2])
            envs.step(np.array([1, 2, 3, 0, 1, 2], np.int32))
            envs.step(np.array([1.0, 2, 3, 0, 1, 2]))

    def test_seeds(self):
        with make(4) as envs:
            a, _ = envs.reset(seed=7)
            b, _ = envs.reset(seed=[7, 8, 9, 10])
            np.testing.assert_array_equal(a, b)  # env i gets seed + i
            c, _ = envs.reset(seed=7)
            np.testing.assert_array_equal(a, c)
            d, _ = envs.reset(seed=[10, 9, 8, 7])
            np.testing.assert_array_equal(d, a[::-1])
            self.assertEqual(len({row.tobytes() for row in a}), 4)  # distinct envs differ
            e, _ = envs.reset()  # unseeded: the streams go on, a new episode
            self.assertFalse(np.array_equal(a, e))
            # A mix of seeds and None: seeded envs as seeded, the others fresh.
            f, _ = envs.reset(seed=[7, None, 9, None])
            np.testing.assert_array_equal(f[[0, 2]], a[[0, 2]])
            self.assertFalse(np.array_equal(f[1], a[1]))

    def test_bad_seeds_refused(self):
        with make(2) as envs:
            for seed in ([1], [1, 2, 3], -1, [0, -5], [0, 1.5]):
                with self.assertRaises(lc.InvalidArgumentError, msg=str(seed)):
                    envs.reset(seed=seed)
            envs.reset(seed=0)

    def test_step_async_wait(self):
        with make(3) as a, make(3) as b:
            a.reset(seed=5)
            b.reset(seed=5)
            for t in range(20):
                actions = np.array([t % 4, (t + 1) % 4, (t + 2) % 4])
                a.step_async(actions)
                with self.assertRaises(lc.FailedPreconditionError):
                    a.step_async(actions)  # one step in flight at a time
                want = b.step(actions)
                got = a.step_wait()
                for x, y in zip(got[:4], want[:4]):
                    np.testing.assert_array_equal(x, y)
            with self.assertRaises(lc.FailedPreconditionError):
                a.step_wait()

    def test_several_streams_equal_one(self):
        rng = np.random.default_rng(0)
        with make(10, autoreset_mode="SAME_STEP", max_episode_steps=30) as one, \
                make(10, autoreset_mode="SAME_STEP", max_episode_steps=30, streams=3) as three:
            self.assertEqual(len(three.vector_ids), 3)
            np.testing.assert_array_equal(one.reset(seed=3)[0], three.reset(seed=3)[0])
            for _ in range(70):
                actions = rng.integers(0, 4, 10)
                r1, r3 = one.step(actions), three.step(actions)
                for x, y in zip(r1[:4], r3[:4]):
                    np.testing.assert_array_equal(x, y)
                self.assertEqual(r1[4].keys(), r3[4].keys())
                if r1[4]:
                    np.testing.assert_array_equal(r1[4]["_final_obs"], r3[4]["_final_obs"])
            mask = np.array([True, False] * 5)
            np.testing.assert_array_equal(one.reset(seed=1, options={"reset_mask": mask})[0],
                                          three.reset(seed=1, options={"reset_mask": mask})[0])

    def test_session_transport_equals_unary(self):
        rng = np.random.default_rng(1)
        with make(5, autoreset_mode="SAME_STEP", max_episode_steps=20) as unary, \
                make(5, autoreset_mode="SAME_STEP", max_episode_steps=20,
                     step_transport="session", streams=2) as session:
            self.assertEqual(session.step_transport, "session")
            np.testing.assert_array_equal(unary.reset(seed=8)[0], session.reset(seed=8)[0])
            for t in range(45):
                actions = rng.integers(0, 4, 5)
                if t % 2:
                    session.step_async(actions)
                    got = session.step_wait()
                else:
                    got = session.step(actions)
                want = unary.step(actions)
                for x, y in zip(got[:4], want[:4]):
                    np.testing.assert_array_equal(x, y)
                self.assertEqual(got[4].keys(), want[4].keys())
            with self.assertRaises(lc.InvalidArgumentError):
                session.step([0, 1])
            session.step([0] * 5)
        with self.assertRaises(ValueError):
            make(1, step_transport="carrier pigeon")

    def test_vector_of_256(self):
        with make(256, streams=2) as envs:
            obs, _ = envs.reset(seed=1000)
            self.assertEqual(obs.shape, (256, 8))
            with make(1) as single:
                np.testing.assert_array_equal(single.reset(seed=1255)[0][0], obs[255])
            done = np.zeros(256, np.bool_)
            for _ in range(40):
                obs, rewards, terminated, truncated, _ = envs.step(lc.heuristic_actions(obs))
                done |= terminated | truncated
            self.assertEqual(rewards.shape, (256,))
            self.assertTrue(np.isfinite(obs).all())

    def test_continuous_steps(self):
        with make(2, continuous=True) as envs:
            obs, _ = envs.reset(seed=2)
            for _ in range(10):
                obs, *_ = envs.step(lc.heuristic_continuous_actions(obs))
            envs.step(np.array([[5.0, -5.0], [0.0, 0.0]]))  # finite values outside: clipped

    def test_render_frames(self):
        with make(2, render_mode="rgb_array") as envs:
            envs.reset(seed=0)
            frames = envs.render()
            self.assertIsInstance(frames, tuple)
            self.assertEqual(len(frames), 2)
            for frame in frames:
                self.assertEqual((frame.shape, frame.dtype), ((400, 600, 3), np.uint8))
                self.assertGreater(len(np.unique(frame.reshape(-1, 3), axis=0)), 2)
        with make(1) as envs:
            envs.reset(seed=0)
            with self.assertRaises(lc.FailedPreconditionError):
                envs.render()


class AutoresetTest(unittest.TestCase):
    """Episodes end by truncation at max_episode_steps=3 (exactly at step 3), so every mode
    can be followed step by step."""

    def run_to_end(self, envs, steps=3):
        results = [envs.step([0, 0]) for _ in range(steps)]
        return results[-1]

    def test_next_step(self):
        with make(2, max_episode_steps=3) as envs:
            first, _ = envs.reset(seed=1)
            for t in range(1, 4):
                obs, rewards, terminated, truncated, infos = envs.step([0, 0])
                self.assertEqual(list(truncated), [t == 3] * 2, t)
                self.assertFalse(terminated.any())
                self.assertEqual(infos, {})
            last = obs
            # The next step only resets: action ignored, reward 0, flags clear, new episode.
            obs, rewards, terminated, truncated, infos = envs.step([2, 2])
            np.testing.assert_array_equal(rewards, [0.0, 0.0])
            self.assertFalse(terminated.any() or truncated.any())
            self.assertFalse(np.array_equal(obs, last))
            self.assertFalse(np.array_equal(obs, first))  # unseeded reset: a fresh episode
            obs2, *_ = envs.step([0, 0])  # then the new episode runs
            self.assertFalse(np.array_equal(obs, obs2))

    def test_same_step(self):
        with make(2, max_episode_steps=3, autoreset_mode="SAME_STEP") as envs, \
                make(2, max_episode_steps=3, autoreset_mode="DISABLED") as ref:
            envs.reset(seed=1)
            ref.reset(seed=1)
            for _ in range(2):
                self.assertEqual(envs.step([0, 0])[4], {})
                ref.step([0, 0])
            obs, rewards, terminated, truncated, infos = envs.step([0, 0])
            ref_obs, ref_rewards, *_ = ref.step([0, 0])
            self.assertTrue(truncated.all())
            np.testing.assert_array_equal(rewards, ref_rewards)  # the final step's reward
            # Exactly Gymnasium's SyncVectorEnv keys for LunarLander (empty env infos).
            self.assertEqual(set(infos), {"final_obs", "_final_obs", "final_info", "_final_info"})
            self.assertEqual(infos["final_obs"].dtype, object)
            self.assertEqual(infos["final_info"], {})
            np.testing.assert_array_equal(infos["_final_obs"], [True, True])
            np.testing.assert_array_equal(infos["_final_info"], [True, True])
            for i in range(2):
                self.assertEqual(infos["final_obs"][i].dtype, np.float32)
                np.testing.assert_array_equal(infos["final_obs"][i], ref_obs[i])
            self.assertFalse(np.array_equal(obs, ref_obs))  # obs is the new episode's first
            obs2, rewards2, *_ = envs.step([0, 0])
            self.assertNotEqual(rewards2[0], 0.0)  # no lost step: the new episode goes on

    def test_same_step_partial(self):
        with make(3, max_episode_steps=3, autoreset_mode="SAME_STEP") as envs:
            envs.reset(seed=1)
            envs.step([0, 0, 0])
            envs.reset(seed=50, options={"reset_mask": np.array([False, True, False])})
            envs.step([0, 0, 0])
            obs, _, _, truncated, infos = envs.step([0, 0, 0])
            np.testing.assert_array_equal(truncated, [True, False, True])
            np.testing.assert_array_equal(infos["_final_obs"], [True, False, True])
            self.assertIsNone(infos["final_obs"][1])
            self.assertIsNotNone(infos["final_obs"][0])

    def test_disabled_and_masks(self):
        with make(3, max_episode_steps=3, autoreset_mode="DISABLED") as envs:
            start, _ = envs.reset(seed=4)
            for _ in range(3):
                obs, _, _, truncated, infos = envs.step([0, 0, 0])
                self.assertEqual(infos, {})
            self.assertTrue(truncated.all())
            with self.assertRaises(lc.FailedPreconditionError) as caught:
                envs.step([0, 0, 0])
            self.assertIn("autoreset is DISABLED", str(caught.exception))
            mask = np.array([True, False, True])
            after, infos = envs.reset(seed=4, options={"reset_mask": mask})
            self.assertEqual(infos, {})
            np.testing.assert_array_equal(after[0], start[0])  # seed 4 + 0 again
            np.testing.assert_array_equal(after[2], start[2])  # seed 4 + 2
            np.testing.assert_array_equal(after[1], obs[1])  # untouched: its last observation
            with self.assertRaises(lc.FailedPreconditionError):
                envs.step([0, 0, 0])  # env 1 is still finished
            envs.reset(options={"reset_mask": np.array([False, True, False])})
            envs.step([0, 0, 0])
            for bad in (np.array([True, False]), np.array([1, 0, 1])):
                with self.assertRaises(lc.InvalidArgumentError):
                    envs.reset(options={"reset_mask": bad})

    def test_termination_and_default_time_limit(self):
        with make(4) as envs:
            obs, _ = envs.reset(seed=20)
            crashed = np.zeros(4, np.bool_)
            for _ in range(400):  # free fall crashes every lander
                obs, rewards, terminated, truncated, _ = envs.step([0] * 4)
                self.assertFalse(truncated.any())
                crashed |= terminated
                if crashed.all():
                    break
            self.assertTrue(crashed.all())
            self.assertIn(-100.0, rewards[terminated])
        with make(4, autoreset_mode="DISABLED") as envs:
            obs, _ = envs.reset(seed=30)
            for t in range(1, 1001):
                obs, _, terminated, truncated, _ = envs.step(hover_actions(obs))
                self.assertFalse(terminated.any(), t)
                self.assertEqual(bool(truncated.any()), t == 1000, t)
            self.assertTrue(truncated.all())  # TimeLimit: exactly 1000 steps


if __name__ == "__main__":
    unittest.main()
