# Copyright 2026 The Lunar Lander Service Authors.
"""Exceptions: every failed call raises a LanderError that carries the gRPC status code
(`.code`, a grpc.StatusCode) and the server's message (`.details`). Each code has its own
subclass, which also derives from the built-in exception a Python user would catch:

    INVALID_ARGUMENT    InvalidArgumentError     (ValueError)
    NOT_FOUND           NotFoundError            (LookupError)
    FAILED_PRECONDITION FailedPreconditionError  (RuntimeError)
    RESOURCE_EXHAUSTED  ResourceExhaustedError   (RuntimeError)
    ABORTED             AbortedError             (RuntimeError)
    UNAUTHENTICATED     UnauthenticatedError     (PermissionError)
    PERMISSION_DENIED   PermissionDeniedError    (PermissionError)
    UNAVAILABLE         UnavailableError         (ConnectionError)
    DEADLINE_EXCEEDED   DeadlineExceededError    (TimeoutError)
    anything else       LanderError              (RuntimeError)

A refused request changes nothing on the server; the env stays usable. UnavailableError from
a session means the stream broke and its envs are gone: make a new env.
"""

from typing import Optional, Union

import grpc


class LanderError(RuntimeError):
    """A call to lander-server failed. `code` is a grpc.StatusCode, `details` its message."""

    code = grpc.StatusCode.UNKNOWN

    def __init__(self, details: str, code: Optional[grpc.StatusCode] = None) -> None:
        if code is not None:
            self.code = code
        self.details = details
        super().__init__(f"{self.code.name}: {details}")


class InvalidArgumentError(LanderError, ValueError):
    code = grpc.StatusCode.INVALID_ARGUMENT


class NotFoundError(LanderError, LookupError):
    code = grpc.StatusCode.NOT_FOUND


class FailedPreconditionError(LanderError):
    code = grpc.StatusCode.FAILED_PRECONDITION


class ResourceExhaustedError(LanderError):
    code = grpc.StatusCode.RESOURCE_EXHAUSTED


class AbortedError(LanderError):
    code = grpc.StatusCode.ABORTED


class UnauthenticatedError(LanderError, PermissionError):
    code = grpc.StatusCode.UNAUTHENTICATED


class PermissionDeniedError(LanderError, PermissionError):
    code = grpc.StatusCode.PERMISSION_DENIED


class UnavailableError(LanderError, ConnectionError):
    code = grpc.StatusCode.UNAVAILABLE


class DeadlineExceededError(LanderError, TimeoutError):
    code = grpc.StatusCode.DEADLINE_EXCEEDED


_BY_CODE = {cls.code: cls for cls in (
    InvalidArgumentError, NotFoundError, FailedPreconditionError, ResourceExhaustedError,
    AbortedError, UnauthenticatedError, PermissionDeniedError, UnavailableError,
    DeadlineExceededError)}
_BY_VALUE = {code.value[0]: code for code in grpc.StatusCode}


def error_for(code: Union[grpc.StatusCode, int], details: str) -> LanderError:
    """The exception for `code` (a grpc.StatusCode or its integer value) and message."""
    if isinstance(code, int):
        code = _BY_VALUE.get(code, grpc.StatusCode.UNKNOWN)
    cls = _BY_CODE.get(code)
    return cls(details) if cls is not None else LanderError(details, code)


def from_rpc_error(error: grpc.RpcError) -> LanderError:
    """The LanderError for a grpc.RpcError raised by a call."""
    code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
    details = error.details() if hasattr(error, "details") else str(error)
    return error_for(code or grpc.StatusCode.UNKNOWN, details or str(error))
