"""demd: a Python client of the demd DEM job service (python/README.md).

The :class:`Client` submits jobs (checked here first against the daemon's served schema, with
its messages), follows their event streams (resuming after a dropped connection), and returns
results as arrays: the series as a pandas DataFrame, a frame's fields as numpy arrays, the
result file as an h5py File or an xarray Dataset. Errors are :class:`ProblemError` exceptions
carrying the daemon's RFC 9457 problem fields.
"""
from .client import FIELD_NAMES, Client, Grid
from .errors import (BadRequest, Conflict, DemdError, Gone, InsufficientStorage, InvalidJob,
                     JobFailed, NotFound, ProblemError, StreamError, Unauthorized, Unavailable)
from .events import Event, SseParser
from .results import open_dataset
from .validation import check_submission, normalize_job, validate_job

__version__ = "0.1.0"

__all__ = ["Client", "Grid", "FIELD_NAMES", "Event", "SseParser", "open_dataset",
           "validate_job", "normalize_job", "check_submission", "DemdError", "ProblemError",
           "BadRequest", "Unauthorized", "NotFound", "Conflict", "Gone", "InvalidJob",
           "Unavailable", "InsufficientStorage", "JobFailed", "StreamError", "__version__"]
