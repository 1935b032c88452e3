"""Exceptions for failed calls: one class per gRPC status code that a
pipeline may want to catch on its own, all derived from ServiceError.

Every exception keeps the server's message (``message``), the status
code (``code``, a ``grpc.StatusCode``) and which service and method failed.
"""

import grpc


class ServiceError(Exception):
    """A toonstyle call failed; ``code`` is the grpc.StatusCode."""

    code = grpc.StatusCode.UNKNOWN

    def __init__(self, message, code=None, service="", method=""):
        self.message = message
        if code is not None:
            self.code = code
        self.service = service
        self.method = method
        where = f"{service}.{method}: " if service else ""
        super().__init__(f"{where}{self.code.name}: {message}")


class InvalidArgument(ServiceError, ValueError):
    code = grpc.StatusCode.INVALID_ARGUMENT


class NotFound(ServiceError, LookupError):
    code = grpc.StatusCode.NOT_FOUND


class AlreadyExists(ServiceError):
    code = grpc.StatusCode.ALREADY_EXISTS


class PermissionDenied(ServiceError, PermissionError):
    code = grpc.StatusCode.PERMISSION_DENIED


class Unauthenticated(ServiceError, PermissionError):
    code = grpc.StatusCode.UNAUTHENTICATED


class ResourceExhausted(ServiceError):
    code = grpc.StatusCode.RESOURCE_EXHAUSTED


class FailedPrecondition(ServiceError):
    code = grpc.StatusCode.FAILED_PRECONDITION


class DeadlineExceeded(ServiceError, TimeoutError):
    code = grpc.StatusCode.DEADLINE_EXCEEDED


class Unavailable(ServiceError, ConnectionError):
    code = grpc.StatusCode.UNAVAILABLE


class Cancelled(ServiceError):
    code = grpc.StatusCode.CANCELLED


_BY_CODE = {cls.code: cls for cls in (
    InvalidArgument, NotFound, AlreadyExists, PermissionDenied, Unauthenticated,
    ResourceExhausted, FailedPrecondition, DeadlineExceeded, Unavailable, Cancelled)}


def from_rpc_error(error, service="", method=""):
    """The ServiceError subclass for a grpc.RpcError (ServiceError itself
    for codes without a class of their own, e.g. INTERNAL, DATA_LOSS)."""
    code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
    details = error.details() if hasattr(error, "details") else str(error)
    cls = _BY_CODE.get(code, ServiceError)
    return cls(details or "", code=code, service=service, method=method)
