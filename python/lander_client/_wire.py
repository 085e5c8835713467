# Copyright 2026 The Lunar Lander Service Authors.
"""The hot path's wire codec: Session step requests are written and step/reset replies read
straight from protobuf's wire format with NumPy, instead of through message objects. Packed
repeated fields are contiguous little-endian arrays on the wire, so actions go out as one
`tobytes()` and observations, rewards and flags come back through `numpy.frombuffer`.

Everything else (and any reply this reader does not recognise field by field) goes through
the generated lander_pb2 messages, so a surprise in the encoding costs speed, never
correctness.
"""

import numpy as np

from lander_client import lander_pb2 as pb

# SessionRequest / SessionResponse field numbers (lander.proto).
_REQ_STEP = 4
_RESP_RESET = 3
_RESP_STEP = 4
_RESET_EPISODE_STARTS = 2  # ResetResponse.episode_starts
_STEP_EPISODE_STARTS = 7  # StepResponse.episode_starts
_WIRE_VARINT, _WIRE_I64, _WIRE_LEN, _WIRE_I32 = 0, 1, 2, 5


def _varint(value):
    out = bytearray()
    while value > 0x7F:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


def _field(number, payload):
    """A length-delimited field: tag, length, bytes."""
    return _varint((number << 3) | _WIRE_LEN) + _varint(len(payload)) + payload


class StepEncoder:
    """SessionRequest{step: StepRequest{vector_id, actions}} bytes for one vector, or with
    `unary` the bare StepRequest bytes (for the unary Step RPC)."""

    def __init__(self, vector_id, unary=False):
        self._vector_id = vector_id
        self._unary = unary
        self._prefix = _varint((1 << 3) | _WIRE_VARINT) + _varint(vector_id)

    def _wrap(self, inner):
        return inner if self._unary else _field(_REQ_STEP, inner)

    def discrete(self, actions):
        """`actions` an integer ndarray. Values in 0..127 are one byte each when packed."""
        if actions.size and (actions.min() < 0 or actions.max() > 127):
            # Multi-byte varints (the server will refuse them): let protobuf encode them.
            request = pb.StepRequest(vector_id=self._vector_id)
            request.discrete_actions.extend(int(a) for a in actions)
            return self._wrap(request.SerializeToString())
        packed = actions.astype(np.uint8).tobytes()
        return self._wrap(self._prefix + (_field(2, packed) if packed else b""))

    def continuous(self, actions):
        """`actions` a float ndarray; sent as float32, row-major [main, lateral] per env."""
        packed = actions.astype("<f4").tobytes()
        return self._wrap(self._prefix + (_field(3, packed) if packed else b""))


def _read_varint(data, pos):
    result = shift = 0
    while True:
        byte = data[pos]
        pos += 1
        result |= (byte & 0x7F) << shift
        if byte < 0x80:
            return result, pos
        shift += 7


def _fields(data, start, end, repeated=None):
    """{field number: [start, end)} of the length-delimited fields in data[start:end], or
    None if any field is not length-delimited or appears twice (then protobuf decodes it).
    Field `repeated` may appear any number of times: {repeated: [spans]}."""
    out = {}
    pos = start
    while pos < end:
        tag, pos = _read_varint(data, pos)
        if tag & 7 != _WIRE_LEN:
            return None
        length, pos = _read_varint(data, pos)
        number = tag >> 3
        if number == repeated:
            out.setdefault(number, []).append((pos, pos + length))
        elif number in out:
            return None
        else:
            out[number] = (pos, pos + length)
        pos += length
    return out if pos == end else None


def _episode_starts(data, spans):
    """[(env_index, state bytes)] of EpisodeStart messages at `spans` of `data`."""
    starts = []
    for begin, end in spans or ():
        start = pb.EpisodeStart.FromString(data[begin:end])
        starts.append((start.env_index, start.state))
    return starts


def _array(data, span, dtype, count):
    if span is None:
        return np.zeros(count, dtype=dtype) if count == 0 else None
    begin, end = span
    array = np.frombuffer(data, dtype=dtype, count=(end - begin) // np.dtype(dtype).itemsize,
                          offset=begin)
    return array.copy() if array.size == count else None


class StepReply:
    """A step or reset result as NumPy arrays (owned, writable)."""

    __slots__ = ("observations", "rewards", "terminated", "truncated", "has_final",
                 "final_observations", "episode_starts", "draining", "raw")

    def __init__(self, num_envs):
        self.observations = np.zeros((num_envs, 8), np.float32)
        self.rewards = np.zeros(num_envs, np.float64)
        self.terminated = np.zeros(num_envs, np.bool_)
        self.truncated = np.zeros(num_envs, np.bool_)
        self.has_final = np.zeros(num_envs, np.bool_)
        self.final_observations = np.zeros((0, 8), np.float32)
        self.episode_starts = []  # [(env_index, EpisodeStart.state)], journaled vectors only
        self.draining = False


def _fast_step(data, num_envs, start, end, is_reset):
    starts_field = _RESET_EPISODE_STARTS if is_reset else _STEP_EPISODE_STARTS
    fields = _fields(data, start, end, starts_field)
    if fields is None:
        return None
    obs = _array(data, fields.get(1), "<f4", num_envs * 8)
    if is_reset:  # ResetResponse has observations and episode starts
        if obs is None or len(fields) != 1 + (starts_field in fields):
            return None
        reply = StepReply(num_envs)
        reply.observations = obs.reshape(num_envs, 8)
        reply.episode_starts = _episode_starts(data, fields.get(starts_field))
        return reply
    reply = StepReply.__new__(StepReply)
    reply.draining = False
    reply.episode_starts = _episode_starts(data, fields.get(starts_field))
    rewards = _array(data, fields.get(2), "<f8", num_envs)
    terminated = _array(data, fields.get(3), np.uint8, num_envs)
    truncated = _array(data, fields.get(4), np.uint8, num_envs)
    if obs is None or rewards is None or terminated is None or truncated is None:
        return None
    if (terminated > 1).any() or (truncated > 1).any():
        return None
    reply.observations = obs.reshape(num_envs, 8)
    reply.rewards = rewards.astype(np.float64, copy=False)
    reply.terminated = terminated.view(np.bool_)
    reply.truncated = truncated.view(np.bool_)
    if 5 in fields:
        has_final = _array(data, fields[5], np.uint8, num_envs)
        if has_final is None or (has_final > 1).any():
            return None
        count = int(has_final.sum())
        final = _array(data, fields.get(6), "<f4", count * 8)
        if final is None:
            return None
        reply.has_final = has_final.view(np.bool_)
        reply.final_observations = final.reshape(count, 8)
    else:
        reply.has_final = np.zeros(num_envs, np.bool_)
        reply.final_observations = np.zeros((0, 8), np.float32)
    return reply


def _slow_step(step, num_envs):
    reply = StepReply(num_envs)
    reply.observations = np.array(step.observations, np.float32).reshape(num_envs, 8)
    if hasattr(step, "rewards"):
        reply.rewards = np.array(step.rewards, np.float64)
        reply.terminated = np.array(step.terminated, np.bool_)
        reply.truncated = np.array(step.truncated, np.bool_)
    if len(step.has_final_observation):
        reply.has_final = np.array(step.has_final_observation, np.bool_)
        reply.final_observations = np.array(step.final_observations, np.float32).reshape(-1, 8)
    reply.episode_starts = [(e.env_index, e.state) for e in step.episode_starts]
    return reply


def decode(data, num_envs):
    """(kind, value) of a SessionResponse: ("step" | "reset", StepReply) on the fast path,
    else the oneof name and the decoded sub-message (e.g. ("error", pb.Error)). A step or
    reset reply from a draining server has StepReply.draining set."""
    if data:
        tag, pos = _read_varint(data, 0)
        number = tag >> 3
        if tag & 7 == _WIRE_LEN and number in (_RESP_STEP, _RESP_RESET):
            length, pos = _read_varint(data, pos)
            if pos + length == len(data):
                reply = _fast_step(data, num_envs, pos, pos + length, number == _RESP_RESET)
                if reply is not None:
                    return ("step" if number == _RESP_STEP else "reset"), reply
    response = pb.SessionResponse.FromString(data)
    kind = response.WhichOneof("response")
    value = getattr(response, kind) if kind else None
    if kind in ("step", "reset"):
        reply = _slow_step(value, num_envs)
        reply.draining = response.draining
        return kind, reply
    return kind, value


def decode_step_response(data, num_envs):
    """A bare StepResponse (the unary Step RPC's reply) as a StepReply."""
    reply = _fast_step(data, num_envs, 0, len(data), False) if data else None
    return reply if reply is not None else _slow_step(pb.StepResponse.FromString(data), num_envs)
