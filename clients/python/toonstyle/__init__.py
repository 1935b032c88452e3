"""toonstyle: a Python client for the toonstyle gRPC services.

The hand-written layer lives here; the generated protobuf/gRPC stubs
(``toonstyle.v1.*_pb2``) are generated from ``proto/`` into a build
directory (see README.md) that must also be on ``sys.path``. The two
directories each hold a ``toonstyle/`` folder and are joined into one
package by ``pkgutil.extend_path``.
"""

from pkgutil import extend_path

__path__ = extend_path(__path__, __name__)  # noqa: F821  (joins the stubs' toonstyle/v1)

from toonstyle.errors import (  # noqa: E402
    AlreadyExists,
    Cancelled,
    DeadlineExceeded,
    FailedPrecondition,
    InvalidArgument,
    NotFound,
    PermissionDenied,
    ResourceExhausted,
    ServiceError,
    Unauthenticated,
    Unavailable,
)
from toonstyle.sequence import JOINTS, Sequence  # noqa: E402
from toonstyle.repository import ModelFiles, load_model_files  # noqa: E402
from toonstyle.jobs import Job, JobFailed, RenderProgress, TrainProgress  # noqa: E402
from toonstyle.client import Client  # noqa: E402

__all__ = [
    "AlreadyExists", "Cancelled", "Client", "DeadlineExceeded", "FailedPrecondition",
    "InvalidArgument", "JOINTS", "Job", "JobFailed", "ModelFiles", "NotFound", "PermissionDenied",
    "RenderProgress", "ResourceExhausted", "Sequence", "ServiceError", "TrainProgress",
    "Unauthenticated", "Unavailable", "load_model_files",
]
