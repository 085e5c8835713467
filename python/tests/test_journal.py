# Copyright 2026 The Lunar Lander Service Authors.
"""The journal's bookkeeping and the wire codec's episode starts and draining notice, without
a server: replies built with lander_pb2 as the server writes them."""

import unittest

import numpy as np

from lander_client import _journal, _wire
from lander_client import lander_pb2 as pb
from lander_client.vector_env import _rotated


def step_response(n, starts=(), draining=False, final=()):
    step = pb.StepResponse(observations=np.arange(n * 8, dtype=np.float32).tolist(),
                           rewards=[0.5] * n, terminated=[False] * n, truncated=[False] * n)
    if final:
        step.has_final_observation.extend(i in final for i in range(n))
        step.final_observations.extend([1.0] * 8 * len(final))
    for index, state in starts:
        step.episode_starts.add(env_index=index, state=state)
    return step, pb.SessionResponse(step=step, draining=draining).SerializeToString()


class WireTest(unittest.TestCase):

    def test_episode_starts_on_the_fast_path_and_the_slow_one(self):
        step, data = step_response(3, [(0, b"a"), (2, b"\x00c")], final=(0, 2))
        kind, reply = _wire.decode(data, 3)
        self.assertEqual(kind, "step")
        self.assertEqual(reply.episode_starts, [(0, b"a"), (2, b"\x00c")])
        self.assertFalse(reply.draining)
        np.testing.assert_array_equal(reply.has_final, [True, False, True])
        unary = _wire.decode_step_response(step.SerializeToString(), 3)
        self.assertEqual(unary.episode_starts, reply.episode_starts)
        _, data = step_response(3, [(1, b"b")], draining=True)
        kind, reply = _wire.decode(data, 3)
        self.assertEqual((kind, reply.draining, reply.episode_starts), ("step", True,
                                                                        [(1, b"b")]))

    def test_reset_with_episode_starts(self):
        reset = pb.ResetResponse(observations=[0.25] * 16)
        reset.episode_starts.add(env_index=1, state=b"s")
        kind, reply = _wire.decode(pb.SessionResponse(reset=reset).SerializeToString(), 2)
        self.assertEqual((kind, reply.episode_starts), ("reset", [(1, b"s")]))
        self.assertEqual(reply.observations.shape, (2, 8))


class JournalTest(unittest.TestCase):

    @staticmethod
    def step(journal, offset, actions, starts=(), obs=0.0, continuous=False):
        request = pb.StepRequest(vector_id=1)
        if continuous:
            request.continuous_actions.extend(np.asarray(actions, np.float32).reshape(-1))
        else:
            request.discrete_actions.extend(actions)
        n = len(actions) // 2 if continuous else len(actions)
        reply = pb.StepResponse(observations=[obs] * 8 * n, rewards=[0.0] * n,
                                terminated=[False] * n, truncated=[False] * n)
        for index, state in starts:
            reply.episode_starts.add(env_index=index, state=state)
        data = reply.SerializeToString()
        journal.record_step(offset, n, request.SerializeToString(),
                            _wire.decode_step_response(data, n), data)

    @staticmethod
    def reset(journal, offset, n, starts):
        reply = pb.ResetResponse(observations=[0.0] * 8 * n)
        for index, state in starts:
            reply.episode_starts.add(env_index=index, state=state)
        data = pb.SessionResponse(reset=reply).SerializeToString()
        journal.record_reset(offset, n, _wire.decode(data, n)[1], data)

    def test_actions_since_each_episode_start(self):
        journal = _journal.Journal(3, limit=5, continuous=False, session_steps=False)
        self.assertFalse(journal.has_episodes(0, 3))
        self.reset(journal, 0, 3, [(0, b"r0"), (1, b"r1"), (2, b"r2")])
        self.step(journal, 0, [1, 2, 3])
        # Env 1's new episode began in this step: its action belongs to the old one.
        self.step(journal, 0, [0, 3, 1], [(1, b"n1")], obs=2.5)
        entries = journal.resume_entries(0, 3)
        self.assertEqual([e.episode_start for e in entries], [b"r0", b"n1", b"r2"])
        self.assertEqual([list(e.discrete_actions) for e in entries], [[1, 0], [], [3, 1]])
        self.assertEqual(list(entries[1].expected_observation), [2.5] * 8)
        self.assertEqual(journal.replay_steps(0, 3), 4)

    def test_parts_are_journaled_at_their_offsets(self):
        journal = _journal.Journal(4, limit=5, continuous=True, session_steps=False)
        self.reset(journal, 0, 2, [(0, b"a"), (1, b"b")])
        self.reset(journal, 2, 2, [(0, b"c"), (1, b"d")])
        self.step(journal, 2, [0.5, -0.5, 0.25, 1.0], continuous=True)
        entries = journal.resume_entries(2, 2)
        self.assertEqual([e.episode_start for e in entries], [b"c", b"d"])
        self.assertEqual(list(entries[0].continuous_actions), [0.5, -0.5])
        self.assertEqual(list(entries[1].continuous_actions), [0.25, 1.0])
        self.assertEqual(journal.replay_steps(0, 2), 0)

    def test_bounded_by_the_limit(self):
        journal = _journal.Journal(2, limit=100, continuous=False, session_steps=False)
        self.reset(journal, 0, 2, [(0, b"s"), (1, b"s")])
        for t in range(1000):  # env 0 begins an episode every 50 steps, env 1 every 100
            starts = [(i, b"t%d" % t) for i in range(2) if (t + 1) % (50 * (i + 1)) == 0]
            self.step(journal, 0, [t % 4, (t + 1) % 4], starts)
            self.assertLessEqual(len(journal._parts[0].requests), 2 * 100 + 2)
        for t in range(20):
            self.step(journal, 0, [3, 2])
        entries = journal.resume_entries(0, 2)
        self.assertEqual(list(entries[0].discrete_actions), [3] * 20)
        self.assertEqual(list(entries[1].discrete_actions), [2] * 20)

    def test_past_the_limit_is_not_resumable(self):
        journal = _journal.Journal(1, limit=3, continuous=False, session_steps=False)
        self.reset(journal, 0, 1, [(0, b"s")])
        for _ in range(4):  # no server does that: the episode would have ended
            self.step(journal, 0, [1])
        with self.assertRaises(_journal.NotResumable):
            journal.resume_entries(0, 1)

    def test_an_env_without_an_episode_is_not_resumable(self):
        journal = _journal.Journal(2, limit=5, continuous=False, session_steps=False)
        self.reset(journal, 0, 2, [(0, b"a")])
        with self.assertRaises(_journal.NotResumable):
            journal.resume_entries(0, 2)

    def test_address_lists_rotate(self):
        self.assertEqual(_rotated("ipv4:a:1,b:2,c:3", 1), "ipv4:b:2,c:3,a:1")
        self.assertEqual(_rotated("ipv4:a:1,b:2,c:3", 3), "ipv4:a:1,b:2,c:3")
        self.assertEqual(_rotated("dns:///lander:50051", 2), "dns:///lander:50051")
        self.assertEqual(_rotated("127.0.0.1:5", 1), "127.0.0.1:5")


if __name__ == "__main__":
    unittest.main()
