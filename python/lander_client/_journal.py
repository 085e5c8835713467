# Copyright 2026 The Lunar Lander Service Authors.
"""What a rebuild of a vector's envs needs, kept on the client since each episode began: the
server's EpisodeStart bytes, the actions sent since, and the last observation seen
(lander.proto, MakeRequest.resume). The server's envs are deterministic, so these rebuild
them exactly on any replica of the same build.

The actions live in preallocated NumPy arrays (one row per env, grown by doubling up to the
episode limit), so that keeping them costs one vectorised write per step.

Thread-safety: none; its RemoteVectorEnv is used by one thread at a time.
"""

import dataclasses

import numpy as np

from lander_client import lander_pb2 as pb

_FIRST_WIDTH = 1024  # actions per env allocated up front (LunarLander's limit is 1000)


@dataclasses.dataclass
class ResumeStats:
    """What resumption did for one env object. rebuilds: server-side vectors rebuilt (one per
    stream that moved); replayed_steps: actions the servers replayed in them;
    rebuild_failures: rebuilds given up (refused, or no server within resume_timeout: the
    error then reached the caller); rebuild_seconds: wall time spent rebuilding (connecting,
    Make with resume), in total and for the last rebuild; drains: moves made because a
    server said it was draining."""

    rebuilds: int = 0
    replayed_steps: int = 0
    rebuild_failures: int = 0
    rebuild_seconds: float = 0.0
    last_rebuild_seconds: float = 0.0
    drains: int = 0


class NotResumable(Exception):
    """The journal cannot describe every env (some env never began an episode, or an
    episode ran past its limit): a rebuild is impossible."""


class Journal:
    """Per env: where its episode began, the actions since, the last observation."""

    def __init__(self, num_envs, limit, continuous):
        self.limit = int(limit)
        self._continuous = continuous
        self.starts = [None] * num_envs
        self.last_obs = np.zeros((num_envs, 8), np.float32)
        # One column past the limit: an env that passed it (a server that does not end
        # episodes there) stays at limit + 1 actions, which resume_entries refuses.
        self._allocate(min(self.limit, _FIRST_WIDTH) + 2, np.zeros(num_envs, np.int64))
        self._bound = 0  # >= counts.max(): checked against the width only when it may pass

    def _allocate(self, width, counts):
        """Tables `width` actions wide, the first counts[i] of row i kept. Each env's next
        action goes to flat position _next[i] (row base + count): one put() per step."""
        n = len(self.starts)
        actions = np.zeros((n, width, 2) if self._continuous else (n, width),
                           np.float32 if self._continuous else np.int32)
        if hasattr(self, "_actions"):
            kept = self._actions.shape[1]
            actions[:, :kept] = self._actions
        self._actions = actions
        # Continuous actions move as one complex64 (8 bytes: the two float32) per step.
        self._flat = (actions.reshape(n * width, 2).view(np.complex64).reshape(-1)
                      if self._continuous else actions.reshape(-1))
        self._base = np.arange(n, dtype=np.int64) * width
        self._next = self._base + counts

    @property
    def counts(self):
        """Actions kept per env (a new array)."""
        return self._next - self._base

    def _make_room(self):
        counts = np.minimum(self.counts, self._actions.shape[1] - 1)
        self._bound = int(counts.max(initial=0))
        width = self._actions.shape[1]
        if self._bound >= width - 1 and width < self.limit + 2:
            self._allocate(min(2 * width, self.limit + 2), counts)
        else:
            self._next = self._base + counts

    def record_step(self, offset, actions, reply):
        """After a step that envs offset.. took: `actions` as sent (flat), `reply` the
        StepReply (its episode_starts indexed from `offset`)."""
        if self._bound >= self._actions.shape[1] - 1:
            self._make_room()
        obs = reply.observations
        if len(obs) == len(self.starts):
            positions = self._next
            np.copyto(self.last_obs, obs)
        else:
            positions = self._next[offset:offset + len(obs)]
            self.last_obs[offset:offset + len(obs)] = obs
        if self._continuous:
            actions = actions.astype(np.float32, copy=False).view(np.complex64)
        self._flat.put(positions, actions)
        positions += 1
        self._bound += 1
        if reply.episode_starts:
            self._begin(offset, reply.episode_starts)

    def record_reset(self, offset, reply):
        """After a reset of envs offset..: the episodes it began, the observations."""
        self.last_obs[offset:offset + len(reply.observations)] = reply.observations
        self._begin(offset, reply.episode_starts)

    def _begin(self, offset, starts):
        for index, state in starts:
            self.starts[offset + index] = state
            self._next[offset + index] = self._base[offset + index]

    def has_episodes(self, offset, count):
        return any(s is not None for s in self.starts[offset:offset + count])

    def replay_steps(self, offset, count):
        return int(self.counts[offset:offset + count].sum())

    def resume_entries(self, offset, count):
        """pb.EnvResume for envs offset .. offset + count - 1; NotResumable if one of them has
        no episode to rebuild."""
        entries, counts = [], self.counts
        for i in range(offset, offset + count):
            if self.starts[i] is None or counts[i] > self.limit:
                raise NotResumable(f"env {i} has no episode the journal can rebuild")
            entry = pb.EnvResume(episode_start=self.starts[i],
                                 expected_observation=self.last_obs[i].tolist())
            taken = self._actions[i, :counts[i]]
            if self._continuous:
                entry.continuous_actions.extend(taken.reshape(-1).tolist())
            else:
                entry.discrete_actions.extend(taken.tolist())
            entries.append(entry)
        return entries
