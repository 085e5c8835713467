# Copyright 2026 The Lunar Lander Service Authors.
"""RemoteVectorEnv: Gymnasium 1.x's VectorEnv contract over lander-server's Session stream.

    with RemoteVectorEnv(64, "127.0.0.1:50051") as envs:
        obs, infos = envs.reset(seed=42)          # env i is seeded with 42 + i
        obs, rewards, terminations, truncations, infos = envs.step(envs.action_space.sample())

Arrays have Gymnasium's dtypes: observations float32 (num_envs, 8), rewards float64,
terminations and truncations bool. Every array returned is owned by the caller.

The envs live on the server as one vector per stream: `streams=k` splits them into k
contiguous parts, each on its own Session (and TCP connection), stepped concurrently. A
refused request (InvalidArgumentError, ...) changes nothing and the env stays usable; with
several streams, actions are checked here first so that no part is stepped when another
part would refuse.

Resumption (resume=True, the default): the env keeps, per env, what a rebuild needs since
its episode began (lander_client._journal). When a stream breaks, the server restarts, a call
returns UNAVAILABLE or the server says it is draining, the envs are rebuilt on the same
target (another replica where it names several) and the call finishes there; the caller sees
latency. `stats` counts what that did. docs/python.md, "Resumption".

Thread-safety: one thread at a time. Not picklable (it owns live streams): make one in each
process instead.
"""

from __future__ import annotations

import dataclasses
import logging
import random
import time
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Sequence, Tuple, Union

import grpc
import numpy as np
from numpy.typing import ArrayLike

from lander_client import _journal
from lander_client import _seeding
from lander_client import _wire
from lander_client import connection as conn
from lander_client import errors
from lander_client import lander_pb2 as pb
from lander_client import spaces
from lander_client._session import Session, unwrap
from lander_client._stream_owner import StreamOwner

if TYPE_CHECKING:  # pragma: no cover
    from lander_client.sb3 import SB3VecEnv

if spaces.HAVE_GYMNASIUM:  # pragma: no cover - not importable in the tests
    import gymnasium.vector
    _VectorEnvBase = gymnasium.vector.VectorEnv
else:
    _VectorEnvBase = _seeding.FallbackEnv

_AUTORESET_PROTO = {
    "NextStep": pb.AUTORESET_MODE_NEXT_STEP,
    "SameStep": pb.AUTORESET_MODE_SAME_STEP,
    "Disabled": pb.AUTORESET_MODE_DISABLED,
}
# (observations, rewards, terminations, truncations, infos)
StepResult = Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]
RENDER_FPS = 50  # LunarLander's metadata["render_fps"]
STEP_METHOD = "/lander.v1.LanderService/Step"
STEP_TRANSPORTS = ("unary", "session")
DRAINING_KEY = "x-lander-draining"  # trailing metadata of a draining server's unary replies
RESUME_CAPABILITY = "resume"
# Faults a rebuild can cure when met while rebuilding: try again (another replica, or the
# same one back) until resume_timeout. FAILED_PRECONDITION / INVALID_ARGUMENT: refused.
_RETRY_CODES = (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED,
                grpc.StatusCode.RESOURCE_EXHAUSTED, grpc.StatusCode.CANCELLED,
                grpc.StatusCode.UNKNOWN, grpc.StatusCode.INTERNAL)
# Codes of a broken stream, or of a unary call whose session has ended, that mean the
# server went away (a live session's NOT_FOUND is the caller's error, not a fault).
_GONE_CODES = _RETRY_CODES[:2] + (grpc.StatusCode.NOT_FOUND,) + _RETRY_CODES[3:]
_FIRST_BACKOFF, _MAX_BACKOFF = 0.05, 1.0  # seconds between rebuild attempts, doubling
_DRAIN_RETRY = 0.2  # seconds before moving off a draining server is tried again
_LOG = logging.getLogger("lander_client")


def _identity(data):
    return data


def _draining(call):
    """Whether a unary call's trailing metadata says the server is draining."""
    metadata = call.trailing_metadata()
    return bool(metadata) and any(key == DRAINING_KEY for key, _ in metadata)


class _Part:
    """One server-side vector on its own Session: envs offset .. offset + num_envs - 1."""

    def __init__(self, channel, session, vector_id, offset, num_envs, unary):
        self.draining = False  # the server said it drains: move when it can
        self.next_move = 0.0  # time.monotonic() before which no move is tried
        self.channel = channel
        self.session = session
        self.vector_id = vector_id
        self.offset = offset
        self.num_envs = num_envs
        self.encoder = _wire.StepEncoder(vector_id, unary=unary)
        self.unary_step = channel.unary_unary(STEP_METHOD, request_serializer=_identity,
                                              response_deserializer=_identity)

    def close(self):
        """Closes the vector and ends the stream; never raises."""
        try:
            if not self.session.broken:
                while self.session.pending:
                    self.session.receive()
                self.session.call(pb.SessionRequest(close=pb.CloseRequest(
                    vector_id=self.vector_id)))
        except errors.LanderError:
            pass
        finally:
            self.session.end()
            self.channel.close()

    def abort(self):
        """Cancels the stream (the server then closes the vector) without waiting."""
        self.session.abort()  # channel.close() could block at interpreter exit

    def gone(self, wait):
        """Whether this part's session has ended (its vector with it), waiting up to `wait`
        seconds for gRPC to notice a server that went away."""
        deadline = time.monotonic() + wait
        while not self.session.gone():
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return True

    def silent(self):
        """Whether the session stream goes unanswered: a GetSpec on it gets no reply within
        the stream's reply timeout (which then breaks it). For a unary step past its deadline:
        a slow server still answers, a blackholed connection does not."""
        if self.session.broken:
            return True
        if self.session.pending:
            return False  # a probe's reply would queue behind replies owed to others
        try:
            self.session.call(pb.SessionRequest(get_spec=pb.GetSpecRequest()))
        except errors.DeadlineExceededError:
            return True
        except errors.LanderError:
            return self.session.broken
        return False


def _target_count(address):
    """How many addresses a target lists (1 for a name or a single address)."""
    scheme, _, rest = address.partition(":")
    return rest.count(",") + 1 if scheme in ("ipv4", "ipv6") else 1


def _rotated(address, shift):
    """`address` with its list of addresses ("ipv4:a,b,c") rotated by `shift`, so that a
    rebuild with pick_first does not go back to a draining replica listed first."""
    scheme, sep, rest = address.partition(":")
    if scheme not in ("ipv4", "ipv6") or "," not in rest:
        return address
    hosts = rest.split(",")
    shift %= len(hosts)
    return scheme + sep + ",".join(hosts[shift:] + hosts[:shift])


def env_options(continuous, gravity, enable_wind, wind_power, turbulence_power,
                max_episode_steps, render):
    """pb.EnvOptions; None leaves a field at Gymnasium's default."""
    options = pb.EnvOptions(continuous=bool(continuous), enable_wind=bool(enable_wind),
                            render=bool(render))
    for name, value in (("gravity", gravity), ("wind_power", wind_power),
                        ("turbulence_power", turbulence_power)):
        if value is not None:
            setattr(options, name, float(value))
    if max_episode_steps is not None:
        options.max_episode_steps = int(max_episode_steps)
    return options


def _step_transport(requested: Optional[str], connection: conn.ConnectionOptions) -> str:
    """The transport of steps: a session's vectors live on the replica its stream went to, and
    round_robin sends each unary call to the next replica, so steps must ride the stream."""
    if requested is None:
        return "session" if connection.round_robin else "unary"
    if requested not in STEP_TRANSPORTS:
        raise ValueError(f"step_transport must be one of {STEP_TRANSPORTS}, got {requested!r}")
    if requested == "unary" and connection.round_robin:
        raise ValueError("step_transport='unary' cannot be used with round_robin=True: each "
                         "unary Step would go to the next replica, which does not hold the "
                         "vector (NOT_FOUND); use step_transport='session' or leave it unset")
    return requested


class RemoteVectorEnv(StreamOwner, _VectorEnvBase):
    """`num_envs` LunarLander-v3 envs on lander-server at `address`.

    Env options are make()'s keyword arguments (None: Gymnasium's default). autoreset_mode:
    AutoresetMode.NEXT_STEP (default), SAME_STEP or DISABLED, or their names.
    render_mode="rgb_array" makes render() return frames. streams: server-side vectors
    (Session streams) the envs are split over. step_transport: "unary" sends steps as unary
    Step calls on the session's vectors, made on the calling thread (gRPC Python's fastest
    path: no hand-off between threads); "session" sends them on the stream. None (default):
    "unary", or "session" with round_robin, whose unary calls would be spread over replicas
    that do not hold the vectors (refused as a ValueError if asked for explicitly). Either
    way the vectors belong to their Session and die with it. step_timeout: the deadline of a
    unary step, and of each reply on the session stream (make, reset, steps), seconds; None:
    none. Connection keywords: see ConnectionOptions, or pass
    `connection=ConnectionOptions(...)`.
    """

    def __init__(self, num_envs: int = 1, address: str = conn.DEFAULT_ADDRESS, *,
                 continuous: bool = False, gravity: Optional[float] = None,
                 enable_wind: bool = False, wind_power: Optional[float] = None,
                 turbulence_power: Optional[float] = None,
                 max_episode_steps: Optional[int] = None,
                 autoreset_mode: Any = spaces.AutoresetMode.NEXT_STEP,
                 render_mode: Optional[str] = None, streams: int = 1,
                 step_transport: Optional[str] = None, step_timeout: float = 60.0,
                 resume: bool = True, resume_timeout: float = 30.0,
                 connection: Optional[conn.ConnectionOptions] = None,
                 **connection_options: Any) -> None:
        self._parts = []
        self._journal = None
        self._resume = bool(resume)
        self._resume_timeout = float(resume_timeout)
        self._refused = False  # a rebuild was refused: faults surface from now on
        self.stats = _journal.ResumeStats()
        self.closed = True
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise TypeError(f"num_envs must be an int, got {num_envs!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r} is not supported: use None or "
                             f"'rgb_array' (frames come from the server's Render RPC)")
        self.connection = connection or conn.ConnectionOptions(address, **connection_options)
        step_transport = _step_transport(step_transport, self.connection)
        self.num_envs = int(num_envs)
        self.step_transport = step_transport
        self._step_timeout = step_timeout
        self._futures = None
        mode = spaces.autoreset_mode(autoreset_mode)
        self.render_mode = render_mode
        self.metadata = {"autoreset_mode": mode, "render_modes": ["rgb_array"],
                         "render_fps": RENDER_FPS}
        self.spec = None
        self.continuous = bool(continuous)
        self._options = env_options(continuous, gravity, enable_wind, wind_power,
                                    turbulence_power, max_episode_steps,
                                    render_mode == "rgb_array")
        self._step_pending = False
        self._sent = None  # the actions of the step in progress, flat
        self._finished = np.zeros(max(self.num_envs, 0), np.bool_)
        self.closed = False
        try:
            self._open(max(1, min(int(streams), self.num_envs)), mode)
        except BaseException:
            self.close()
            raise
        self._make_spaces()
        if self._journaled:
            self._journal = _journal.Journal(self.num_envs, self.max_episode_steps,
                                             self.continuous, step_transport == "session")

    # ---- construction -----------------------------------------------------------------------

    def _open(self, streams, mode):
        self._metadata = self.connection.metadata()
        self._autoreset = _AUTORESET_PROTO[mode.value]
        sizes = [self.num_envs // streams + (k < self.num_envs % streams)
                 for k in range(streams)]
        offset = 0
        for k, size in enumerate(sizes):
            self._parts.append(self._open_part(k, offset, size, self.connection))
            offset += size

    def _open_part(self, k, offset, size, connection, resume=()):
        """A new session and vector for envs offset .. offset + size - 1 (the first one also
        fetches the Spec); with `resume`, rebuilt from those pb.EnvResume entries."""
        channel = conn.make_channel(connection, connection_index=k)
        try:
            conn.wait_ready(channel, connection)
            session = Session(channel, self._metadata, reply_timeout=self._step_timeout)
        except BaseException:
            channel.close()
            raise
        try:
            if not self._parts:
                self.server_spec = session.call(pb.SessionRequest(
                    get_spec=pb.GetSpecRequest()))
                self._journaled = (self._resume and self.num_envs > 0 and
                                   RESUME_CAPABILITY in self.server_spec.capabilities)
            made = session.call(pb.SessionRequest(make=pb.MakeRequest(
                options=self._options, num_envs=size if self.num_envs > 0 else self.num_envs,
                autoreset_mode=self._autoreset, journal=self._journaled, resume=resume)))
        except BaseException:
            session.end()
            channel.close()
            raise
        return _Part(channel, session, made.vector_id, offset, size,
                     self.step_transport == "unary")

    def _make_spaces(self):
        box = self.server_spec.observation_space
        self.single_observation_space = spaces.Box(np.array(box.low, np.float32),
                                                   np.array(box.high, np.float32),
                                                   dtype=np.float32)
        if self.continuous:
            act = self.server_spec.continuous_action_space
            self.single_action_space = spaces.Box(np.array(act.low, np.float32),
                                                  np.array(act.high, np.float32),
                                                  dtype=np.float32)
        else:
            self.single_action_space = spaces.Discrete(self.server_spec.discrete_actions)
        self.observation_space = spaces.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = spaces.batch_space(self.single_action_space, self.num_envs)
        limit = self._options.max_episode_steps if self._options.HasField(
            "max_episode_steps") else self.server_spec.default_max_episode_steps
        self.max_episode_steps = limit

    @property
    def autoreset_mode(self) -> Any:
        return self.metadata["autoreset_mode"]

    @property
    def vector_ids(self) -> List[int]:
        """The server's handles of this env's vectors, one per stream."""
        return [part.vector_id for part in self._parts]

    @property
    def unwrapped(self) -> RemoteVectorEnv:
        return self

    # ---- reset ------------------------------------------------------------------------------

    def reset(self, *, seed: Union[int, Sequence[Optional[int]], None] = None,
              options: Optional[Dict[str, Any]] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        """Resets every env, or with options={"reset_mask": bool array} only the envs marked
        True (the others keep their state and report their last observation). seed: None
        (continue each env's random stream), an int (env i gets seed + i) or a list of one
        int-or-None per env. Returns (observations, infos); infos is {} as Gymnasium's."""
        self._check_idle()
        mask = None if not options else options.get("reset_mask")
        if mask is not None:
            mask = np.asarray(mask)
            if mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
                raise errors.InvalidArgumentError(
                    f"reset_mask must be a bool array of shape ({self.num_envs},), got dtype "
                    f"{mask.dtype} shape {mask.shape}")
        obs = None
        for seeds, phase_mask in self._reset_phases(seed, mask):
            obs = self._reset_once(seeds, phase_mask)
        if mask is None:
            self._finished[:] = False
        else:
            self._finished[mask] = False
        _seeding.reseed(self, seed)  # np_random, as gymnasium.vector.VectorEnv.reset
        return obs, {}

    def _reset_phases(self, seed, mask):
        """[(seeds or None, mask or None)]: one reset request per phase, two when a seed list
        mixes ints and None (the seeded envs first, then the unseeded ones)."""
        if seed is None:
            return [(None, mask)]
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise errors.InvalidArgumentError(
                    f"got {len(seeds)} seeds for {self.num_envs} envs: give one per env, or a "
                    f"single int (env i gets seed + i)")
        for s in seeds:
            if s is not None and (isinstance(s, bool) or not isinstance(s, (int, np.integer))
                                  or not 0 <= int(s) < 2**64):
                raise errors.InvalidArgumentError(
                    f"seed {s!r} is not an integer in [0, 2**64): seeds must be non-negative "
                    f"integers (or None for no seed)")
        seeded = np.array([s is not None for s in seeds])
        values = np.array([0 if s is None else int(s) for s in seeds], np.uint64)
        if seeded.all():
            return [(values, mask)]
        selected = np.ones(self.num_envs, np.bool_) if mask is None else mask
        phases = []
        if (selected & seeded).any():
            phases.append((values, selected & seeded))
        phases.append((None, selected & ~seeded))
        return phases

    def _reset_once(self, seeds, mask):
        def request_for(part):
            request = pb.SessionRequest()
            reset = request.reset
            reset.vector_id = part.vector_id
            window = slice(part.offset, part.offset + part.num_envs)
            if seeds is not None:
                reset.seeds.extend(int(s) for s in seeds[window])
            if mask is not None:
                reset.mask.extend(bool(m) for m in mask[window])
            return request.SerializeToString()

        for part in self._parts:
            part.session.send(request_for(part))
        replies = self._receive_all("reset", request_for)
        return self._concat([r.observations for r in replies])

    # ---- step -------------------------------------------------------------------------------

    def step_async(self, actions: ArrayLike) -> None:
        """Sends the step without waiting for its result (fetch it with step_wait), so that the
        caller's work overlaps the server's physics."""
        requests = self._step_requests(actions)
        if self.step_transport == "unary":
            self._futures = [part.unary_step.future(request, timeout=self._step_timeout,
                                                    metadata=self._metadata)
                             for part, request in zip(self._parts, requests)]
        else:
            for part, request in zip(self._parts, requests):
                part.session.send(request)
        self._step_pending = True

    def step_wait(self) -> StepResult:
        """The result of the step sent by step_async: (observations, rewards, terminations,
        truncations, infos)."""
        if not self._step_pending:
            raise errors.FailedPreconditionError("step_wait without a pending step_async")
        self._step_pending = False
        if self.step_transport == "unary":
            futures, self._futures = self._futures, None
            return self._step_result(self._unary_replies(futures))
        return self._step_result(self._receive_all("step", self._step_request))

    def step(self, actions: ArrayLike) -> StepResult:
        """One action per env (ints for Discrete(4), [main, lateral] pairs for the continuous
        lander). Returns (observations, rewards, terminations, truncations, infos)."""
        if self.step_transport != "unary":
            self.step_async(actions)
            return self.step_wait()
        requests = self._step_requests(actions)
        # The other parts as futures, the first one blocking on this thread.
        calls = [part.unary_step.future(request, timeout=self._step_timeout,
                                        metadata=self._metadata)
                 for part, request in zip(self._parts[1:], requests[1:])]
        first = self._parts[0].unary_step
        calls.insert(0, lambda: first.with_call(requests[0], timeout=self._step_timeout,
                                                metadata=self._metadata))
        return self._step_result(self._unary_replies(calls))

    def _step_requests(self, actions):
        """The step's StepRequest bytes, one per part (kept for a rebuild's resend)."""
        self._check_idle()
        actions = self._action_array(actions)
        if len(self._parts) > 1:
            self._check_actions(actions)
        self._sent = actions
        self._requests = [self._step_request(part) for part in self._parts]
        return self._requests

    def _step_window(self, part):
        width = 2 if self.continuous else 1
        return self._sent[part.offset * width:(part.offset + part.num_envs) * width]

    def _step_request(self, part):
        window = self._step_window(part)
        return (part.encoder.continuous(window) if self.continuous else
                part.encoder.discrete(window))

    def _unary_replies(self, calls):
        """Replies of unary steps (futures, or callables for blocking calls returning
        (response, call)), in part order; waits for all, rebuilds the parts whose server went
        away, then raises the first error."""
        replies, failure = [], None
        for index, call in enumerate(calls):
            part = self._parts[index]
            try:
                if callable(call) and not hasattr(call, "result"):
                    data, call = call()
                else:
                    data = call.result()
                reply = _wire.decode_step_response(data, part.num_envs)
                if self._journal is not None:
                    reply.draining = _draining(call)
                    reply.raw = data
            except grpc.RpcError as error:
                fault = errors.from_rpc_error(error)
                try:
                    reply = self._recover(index, fault, self._unary_step_on)
                except errors.LanderError as error:
                    failure = failure or error
                    continue
            replies.append(self._record_step(index, reply))
        self._move_draining()
        return self._raise_or(replies, failure)

    def _unary_step_on(self, part):
        """The current step sent again to `part` (rebuilt) as a blocking unary call."""
        try:
            data, call = part.unary_step.with_call(
                self._step_request(part), timeout=self._step_timeout, metadata=self._metadata)
        except grpc.RpcError as error:
            raise errors.from_rpc_error(error) from None
        reply = _wire.decode_step_response(data, part.num_envs)
        reply.draining = _draining(call)
        reply.raw = data
        return reply

    def _record_step(self, index, reply):
        if self._journal is not None:
            part = self._parts[index]
            self._journal.record_step(part.offset, part.num_envs, self._requests[index],
                                      reply, reply.raw)
            if reply.draining:
                part.draining = True
        return reply

    def _step_result(self, replies):
        if len(replies) == 1:
            r = replies[0]
            obs, rewards, terminated, truncated = (r.observations, r.rewards, r.terminated,
                                                   r.truncated)
        else:
            obs = self._concat([r.observations for r in replies])
            rewards = np.concatenate([r.rewards for r in replies])
            terminated = np.concatenate([r.terminated for r in replies])
            truncated = np.concatenate([r.truncated for r in replies])
        infos = {}
        if self.metadata["autoreset_mode"] is spaces.AutoresetMode.SAME_STEP:
            infos = self._final_infos(replies)
        elif self.metadata["autoreset_mode"] is spaces.AutoresetMode.DISABLED:
            self._finished |= terminated | truncated
        return obs, rewards, terminated, truncated, infos

    def _action_array(self, actions):
        actions = np.asarray(actions)
        if self.continuous:
            if actions.dtype.kind not in "fiub":
                raise errors.InvalidArgumentError(
                    f"continuous actions must be numbers, got dtype {actions.dtype}")
            return actions.astype(np.float32, copy=False).reshape(-1)
        if actions.dtype.kind not in "iu":
            if actions.dtype.kind != "f" or not np.array_equal(actions, np.floor(actions)):
                raise errors.InvalidArgumentError(
                    f"discrete actions must be integers 0..3, got {actions.dtype} values")
            actions = actions.astype(np.int64)
        return actions.reshape(-1)

    def _check_actions(self, actions):
        """With several streams, what the server would refuse is refused here, before any
        part is stepped (the server's own checks are per part)."""
        width = 2 if self.continuous else 1
        if actions.size != self.num_envs * width:
            raise errors.InvalidArgumentError(
                f"got {actions.size} {'continuous action values' if self.continuous else 'discrete actions'} "
                f"for a vector of {self.num_envs} envs: send {self.num_envs * width}")
        if self.continuous:
            bad = np.flatnonzero(~np.isfinite(actions))
            if bad.size:
                raise errors.InvalidArgumentError(
                    f"action of env {bad[0] // 2} has a value that is not finite; send values "
                    f"in [-1, 1] (finite values outside are clipped)")
        else:
            bad = np.flatnonzero((actions < 0) | (actions >= self.single_action_space.n))
            if bad.size:
                raise errors.InvalidArgumentError(
                    f"action of env {bad[0]} is {actions[bad[0]]}, outside the discrete action "
                    f"space 0..3")
        if (self.metadata["autoreset_mode"] is spaces.AutoresetMode.DISABLED and
                self._finished.any()):
            raise errors.FailedPreconditionError(
                f"env {np.flatnonzero(self._finished)[0]} has finished its episode and "
                f"autoreset is DISABLED: reset it (with a mask selecting it) before stepping again")

    def _final_infos(self, replies):
        """SAME_STEP's infos exactly as Gymnasium's SyncVectorEnv fills them for LunarLander
        (whose own infos are empty): nothing when no env finished; else final_obs (object
        array, the last observation where an env finished, None elsewhere), final_info ({}: the
        finished envs' own infos were empty) and their masks."""
        has_final = (replies[0].has_final if len(replies) == 1 else
                     np.concatenate([r.has_final for r in replies]))
        if not has_final.any():
            return {}
        final_obs = np.full(self.num_envs, None, dtype=object)
        rows = (replies[0].final_observations if len(replies) == 1 else
                np.concatenate([r.final_observations for r in replies]))
        for row, i in zip(rows, np.flatnonzero(has_final)):
            final_obs[i] = row
        return {"final_obs": final_obs, "_final_obs": has_final.copy(),
                "final_info": {}, "_final_info": has_final.copy()}

    # ---- render -----------------------------------------------------------------------------

    def render(self) -> Tuple[np.ndarray, ...]:
        """A tuple of num_envs frames, each (400, 600, 3) uint8 (Gymnasium's rgb_array),
        drawn by the server. Needs render_mode="rgb_array"."""
        self._check_idle()
        if self.render_mode != "rgb_array":
            raise errors.FailedPreconditionError(
                "this env was made with render_mode=None: make it with "
                "render_mode='rgb_array' to get frames")
        for part in self._parts:
            for i in range(part.num_envs):
                part.session.send_message(pb.SessionRequest(render=pb.RenderRequest(
                    vector_id=part.vector_id, env_index=i, format=pb.IMAGE_FORMAT_RGB)))
        frames, failure = [], None
        for part in self._parts:
            for _ in range(part.num_envs):
                try:
                    image = unwrap(pb.SessionResponse.FromString(part.session.receive()))
                    frames.append(np.frombuffer(image.data, np.uint8).reshape(
                        image.height, image.width, 3).copy())
                except errors.LanderError as error:
                    failure = failure or error
        if failure is not None:
            raise failure
        return tuple(frames)

    # ---- plumbing ---------------------------------------------------------------------------

    def _check_idle(self):
        if self.closed:
            raise errors.FailedPreconditionError("this env is closed: make a new one")
        if self._step_pending:
            raise errors.FailedPreconditionError(
                "a step_async is pending: call step_wait before anything else")

    def _receive_all(self, kind, request_for):
        """One reply from every part (all are drained even if one failed), the parts whose
        stream broke rebuilt and their request (request_for(part): the serialized
        SessionRequest) sent again; raises the first error."""
        replies, failure = [], None
        for index, part in enumerate(self._parts):
            try:
                try:
                    value = self._receive(part, kind)
                except errors.LanderError as fault:
                    if not part.session.broken:  # an in-band refusal: the caller's error
                        raise

                    def resend(new_part):
                        new_part.session.send(request_for(new_part))
                        return self._receive(new_part, kind)

                    value = self._recover(index, fault, resend)
            except errors.LanderError as error:
                failure = failure or error
                continue
            part = self._parts[index]
            if self._journal is not None:
                if kind == "step":
                    self._record_step(index, value)
                else:
                    self._journal.record_reset(part.offset, part.num_envs, value, value.raw)
                    part.draining = part.draining or value.draining
            replies.append(value)
        self._move_draining()
        return self._raise_or(replies, failure)

    @staticmethod
    def _receive(part, kind):
        data = part.session.receive()
        got, value = _wire.decode(data, part.num_envs)
        if got == "error":
            raise errors.error_for(value.code, value.message)
        if got != kind:
            raise errors.LanderError(f"expected a {kind} reply from the server, got {got!r}")
        value.raw = data
        return value

    # ---- resumption -------------------------------------------------------------------------

    def _can_rebuild(self, part, fault):
        """Whether `fault` (met by a call on `part`) means the part's server went away: its
        stream broke, a call found no server, a call timed out and the session stream is
        silent too, or a call found no vector (NOT_FOUND) on a server whose session with this
        part has ended (a new process)."""
        if self._journal is None or self._refused or self.closed:
            return False
        if fault.code not in _GONE_CODES:
            return False
        if part.session.broken or fault.code is grpc.StatusCode.UNAVAILABLE:
            return True
        if fault.code is grpc.StatusCode.DEADLINE_EXCEEDED:
            return part.silent()
        return part.gone(wait=1.0)

    def _recover(self, index, fault, finish):
        """Rebuilds part `index` after `fault` and returns finish(new part), the caller's call
        made again there; again while faults a rebuild can cure recur, until resume_timeout.
        Raises `fault` (or the refusal) when the fault is not one to rebuild for."""
        if not self._can_rebuild(self._parts[index], fault):
            raise fault
        deadline = time.monotonic() + self._resume_timeout
        while True:
            part = self._rebuild(index, fault, deadline)
            try:
                return finish(part)
            except errors.LanderError as error:
                if not self._can_rebuild(part, error) or time.monotonic() >= deadline:
                    raise
                fault = error

    def _rebuild(self, index, fault, deadline, attempts=None):
        """Replaces part `index` by a vector rebuilt from the journal on a new session (at most
        `attempts` tries, else until `deadline`). Gives up by raising `fault` with the reason
        (counted and logged); a refusal also stops later rebuilds."""
        old = self._parts[index]
        began = time.monotonic()
        try:
            resume = (self._journal.resume_entries(old.offset, old.num_envs)
                      if self._journal.has_episodes(old.offset, old.num_envs) else ())
        except _journal.NotResumable as reason:
            self._give_up(fault, str(reason), refused=True)
        delay, attempt, shift = _FIRST_BACKOFF, 0, random.randrange(1 << 16)
        while True:
            attempt += 1
            remaining = max(deadline - time.monotonic(), 0.05)
            target = dataclasses.replace(
                self.connection, address=_rotated(self.connection.address, shift + attempt),
                connect_timeout=min(self.connection.connect_timeout, remaining))
            try:
                part = self._open_part(index, old.offset, old.num_envs, target, resume)
                break
            except errors.LanderError as error:
                refused = error.code in (grpc.StatusCode.FAILED_PRECONDITION,
                                         grpc.StatusCode.INVALID_ARGUMENT)
                if (refused or error.code not in _RETRY_CODES or attempt == attempts or
                        time.monotonic() + delay >= deadline):
                    self._give_up(fault, f"{error} (after {attempt} attempts)", refused, error,
                                  log=_LOG.debug if attempts and not refused else None)
            if not attempts:  # a move tries the next replica at once
                time.sleep(delay)
                delay = min(2 * delay, _MAX_BACKOFF)
        self._parts[index] = part
        if old.draining and not old.session.gone():
            old.close()  # tell the draining server we are gone
        else:
            old.abort()
        took = time.monotonic() - began
        replayed = self._journal.replay_steps(old.offset, old.num_envs) if resume else 0
        self.stats.rebuilds += 1
        self.stats.replayed_steps += replayed
        self.stats.rebuild_seconds += took
        self.stats.last_rebuild_seconds = took
        _LOG.info("lander_client: rebuilt envs %d..%d (%d steps replayed) in %.3f s after %s",
                  old.offset, old.offset + old.num_envs - 1, replayed, took, fault)
        return part

    def _give_up(self, fault, reason, refused, cause=None, log=None):
        self.stats.rebuild_failures += 1
        self._refused = self._refused or refused
        (log or _LOG.warning)("lander_client: could not rebuild the envs after %s: %s",
                              fault, reason)
        raise errors.error_for(fault.code, f"{fault.details} (rebuilding the envs on a server "
                                           f"failed: {reason})") from cause

    def _move_draining(self):
        """Moves the parts whose server said it drains to another server (one attempt per
        listed address, so the draining one is skipped; on failure they stay and the move is
        tried again later)."""
        if self._journal is None or not any(part.draining for part in self._parts):
            return  # the common case, checked on every step: no clock read
        now = time.monotonic()
        for index, part in enumerate(self._parts):
            if not part.draining or now < part.next_move or self._refused:
                continue
            fault = errors.UnavailableError("the server is draining")
            try:
                self._rebuild(index, fault, now + self.connection.connect_timeout,
                              attempts=_target_count(self.connection.address))
                self.stats.drains += 1
            except errors.LanderError:
                if not self._refused:  # not a failure: the old vector still works
                    self.stats.rebuild_failures -= 1
                part.next_move = time.monotonic() + _DRAIN_RETRY

    def _raise_or(self, replies, failure):
        if failure is not None:
            if len(self._parts) > 1 and replies:
                failure = errors.error_for(
                    failure.code, failure.details + " (with several streams, the other parts "
                    "of the vector did complete this request)")
            raise failure
        return replies

    @staticmethod
    def _concat(arrays):
        return arrays[0] if len(arrays) == 1 else np.concatenate(arrays)

    def close(self, **kwargs: Any) -> None:
        """Closes the envs on the server and ends the streams. Idempotent; never raises."""
        parts, self._parts = self._parts, []
        for part in parts:
            part.close()
        if self._futures:
            for future in self._futures:
                future.cancel()
        self._futures = None
        self._step_pending = False
        self.closed = True

    def __del__(self):
        # No round trips here: at interpreter exit gRPC's threads may be gone already.
        parts, self._parts = getattr(self, "_parts", []), []
        for part in parts:
            part.abort()


    def __repr__(self) -> str:
        return (f"RemoteVectorEnv(num_envs={self.num_envs}, address={self.connection.address!r}, "
                f"continuous={self.continuous}, autoreset_mode={self.autoreset_mode.name}, "
                f"streams={len(self._parts)}, step_transport={self.step_transport!r})")

    def to_sb3(self) -> SB3VecEnv:
        """This vector as a Stable-Baselines3 VecEnv (needs autoreset_mode=SAME_STEP)."""
        from lander_client.sb3 import SB3VecEnv
        return SB3VecEnv(self)
