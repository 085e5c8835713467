# Copyright 2026 The Lunar Lander Service Authors.
"""What a rebuild of a vector's envs needs, kept on the client since each episode began: the
server's EpisodeStart bytes, the actions sent since, and the last observation seen
(lander.proto, MakeRequest.resume). The server's envs are deterministic, so these rebuild
them exactly on any replica of the same build.

Keeping them costs a list append per step: the journal holds the (immutable) request and
reply bytes, and decodes the actions and the last observations only when a rebuild needs
them. Bounded: requests older than every env's episode start are dropped, so at most about
twice the episode limit are held.

Thread-safety: none; its RemoteVectorEnv is used by one thread at a time.
"""

import dataclasses

import numpy as np

from lander_client import _wire
from lander_client import lander_pb2 as pb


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


class _PartLog:
    """The journal of one server-side vector (one stream) of `count` envs."""

    def __init__(self, count):
        self.starts = [None] * count
        self.begin = [0] * count  # per env: absolute index of its episode's first request
        self.requests = []  # the step requests sent since the oldest episode began
        self.first = 0  # absolute index of requests[0]
        self.last_reply = None  # (serialized reply, whether a SessionResponse)


class Journal:
    """Per env: where its episode began, the actions since, the last observation.

    Nothing is decoded or copied while stepping: each step keeps a reference to the request
    bytes it sent (its actions, packed) and to the reply bytes it got (its observations);
    both are immutable. A rebuild decodes what it needs from them."""

    def __init__(self, num_envs, limit, continuous, session_steps):
        self.limit = int(limit)
        self._continuous = continuous
        self._session_steps = session_steps
        self._parts = {}  # offset -> _PartLog
        self._most = 2 * self.limit + 2  # requests held per part before a trim
        self._num_envs = num_envs

    def _part(self, offset, count):
        log = self._parts.get(offset)
        if log is None:
            log = self._parts[offset] = _PartLog(count)
        return log

    def record_step(self, offset, count, request, reply, data):
        """After a step of envs offset .. offset + count - 1: `request` the bytes sent,
        `reply` the StepReply (episode_starts indexed from `offset`), `data` its bytes."""
        log = self._parts.get(offset) or self._part(offset, count)
        log.requests.append(request)
        log.last_reply = (data, self._session_steps)
        if reply.episode_starts:
            self._begin(log, reply.episode_starts)
        if len(log.requests) > self._most:
            self._trim(log)

    def record_reset(self, offset, count, reply, data):
        """After a reset of envs offset ..: the episodes it began, its reply's bytes."""
        log = self._part(offset, count)
        log.last_reply = (data, True)
        self._begin(log, reply.episode_starts)

    def _begin(self, log, starts):
        now = log.first + len(log.requests)  # the request that began it is not replayed
        for index, state in starts:
            log.starts[index] = state
            log.begin[index] = now

    def _trim(self, log):
        """Drops the requests no episode needs (older envs are past the limit anyway)."""
        end = log.first + len(log.requests)
        keep = max(min(log.begin), end - self.limit - 1)
        del log.requests[:keep - log.first]
        log.first = keep

    def has_episodes(self, offset, count):
        log = self._parts.get(offset)
        return log is not None and any(s is not None for s in log.starts)

    def replay_steps(self, offset, count):
        log = self._parts.get(offset)
        end = log.first + len(log.requests)
        return sum(end - b for b in log.begin)

    def _actions(self, request):
        """The actions a step request carried, (count,) int32 or (count, 2) float32."""
        step = (pb.SessionRequest.FromString(request).step if self._session_steps else
                pb.StepRequest.FromString(request))
        if self._continuous:
            return np.array(step.continuous_actions, np.float32).reshape(-1, 2)
        return np.array(step.discrete_actions, np.int32)

    def _last_observations(self, log, count):
        data, is_session = log.last_reply
        if is_session:
            return _wire.decode(data, count)[1].observations
        return _wire.decode_step_response(data, count).observations

    def resume_entries(self, offset, count):
        """pb.EnvResume for envs offset .. offset + count - 1; NotResumable if one of them has
        no episode to rebuild."""
        log = self._parts.get(offset)
        if log is None or log.last_reply is None:
            raise NotResumable("no episode began yet")
        end = log.first + len(log.requests)
        for i in range(count):
            if log.starts[i] is None or end - log.begin[i] > self.limit:
                raise NotResumable(f"env {offset + i} has no episode the journal can rebuild")
        first = min(log.begin)
        taken = [self._actions(r) for r in log.requests[first - log.first:]]
        obs = self._last_observations(log, count)
        entries = []
        for i in range(count):
            entry = pb.EnvResume(episode_start=log.starts[i],
                                 expected_observation=obs[i].tolist())
            mine = [a[i] for a in taken[log.begin[i] - first:]]
            if self._continuous:
                entry.continuous_actions.extend(np.array(mine, np.float32).reshape(-1).tolist())
            else:
                entry.discrete_actions.extend(int(a) for a in mine)
            entries.append(entry)
        return entries
