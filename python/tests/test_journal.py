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

    def reply(self, n, starts=(), obs=0.0):
        reply = _wire.StepReply(n)
        reply.observations[:] = obs
        reply.episode_starts = list(starts)
        return reply

    def test_actions_since_each_episode_start(self):
        journal = _journal.Journal(3, limit=5, continuous=False)
        self.assertFalse(journal.has_episodes(0, 3))
        journal.record_reset(0, self.reply(3, [(0, b"r0"), (1, b"r1"), (2, b"r2")]))
        journal.record_step(0, np.array([1, 2, 3]), self.reply(3))
        # Env 1's new episode began in this step: its action belongs to the old one.
        journal.record_step(0, np.array([0, 3, 1]), self.reply(3, [(1, b"n1")], obs=2.5))
        entries = journal.resume_entries(0, 3)
        self.assertEqual([e.episode_start for e in entries], [b"r0", b"n1", b"r2"])
        self.assertEqual([list(e.discrete_actions) for e in entries], [[1, 0], [], [3, 1]])
        self.assertEqual(list(entries[1].expected_observation), [2.5] * 8)
        self.assertEqual(journal.replay_steps(0, 3), 4)

    def test_parts_are_journaled_at_their_offsets(self):
        journal = _journal.Journal(4, limit=5, continuous=True)
        journal.record_reset(0, self.reply(2, [(0, b"a"), (1, b"b")]))
        journal.record_reset(2, self.reply(2, [(0, b"c"), (1, b"d")]))
        journal.record_step(2, np.array([0.5, -0.5, 0.25, 1.0], np.float32), self.reply(2))
        entries = journal.resume_entries(2, 2)
        self.assertEqual([e.episode_start for e in entries], [b"c", b"d"])
        self.assertEqual(list(entries[0].continuous_actions), [0.5, -0.5])
        self.assertEqual(journal.replay_steps(0, 2), 0)

    def test_grows_to_the_limit_and_no_further(self):
        journal = _journal.Journal(1, limit=3000, continuous=False)
        journal.record_reset(0, self.reply(1, [(0, b"s")]))
        for t in range(3000):
            journal.record_step(0, np.array([t % 4]), self.reply(1))
        actions = journal.resume_entries(0, 1)[0].discrete_actions
        self.assertEqual(list(actions), [t % 4 for t in range(3000)])
        for _ in range(3):  # past the limit (no server does that): no crash, no rebuild
            journal.record_step(0, np.array([1]), self.reply(1))
        with self.assertRaises(_journal.NotResumable):
            journal.resume_entries(0, 1)
        journal.record_step(0, np.array([1]), self.reply(1, [(0, b"t")]))
        self.assertEqual(list(journal.resume_entries(0, 1)[0].discrete_actions), [])

    def test_an_env_without_an_episode_is_not_resumable(self):
        journal = _journal.Journal(2, limit=5, continuous=False)
        journal.record_reset(0, self.reply(2, [(0, b"a")]))
        with self.assertRaises(_journal.NotResumable):
            journal.resume_entries(0, 2)

    def test_address_lists_rotate(self):
        self.assertEqual(_rotated("ipv4:a:1,b:2,c:3", 1), "ipv4:b:2,c:3,a:1")
        self.assertEqual(_rotated("ipv4:a:1,b:2,c:3", 3), "ipv4:a:1,b:2,c:3")
        self.assertEqual(_rotated("dns:///lander:50051", 2), "dns:///lander:50051")
        self.assertEqual(_rotated("127.0.0.1:5", 1), "127.0.0.1:5")


if __name__ == "__main__":
    unittest.main()
