"""Data in, models out: measured FRFs and time records, versioned model files, safe writes.

Modules
-------
frf           FRF from CSV/NPZ/``control.FrequencyResponseData`` (:func:`read_frf`)
records       time records ``u, y[, r]`` from CSV/NPZ (:func:`read_time_record`)
model_files   the versioned ``muarc-model`` JSON format (:func:`save_model`, :func:`load_model`)
safe_output   temporary sibling + atomic move; no overwrite without ``force``
"""

from muarc.io.errors import DataFileError, IOFormatError, ModelFileError, OutputExistsError
from muarc.io.frf import FRFData, as_frf_data, read_frf, write_frf
from muarc.io.model_files import (
    FORMAT_VERSION,
    ModelFile,
    file_digest,
    load_model,
    provenance,
    save_model,
    system_from_dict,
    system_to_dict,
)
from muarc.io.records import TimeRecord, read_time_record, write_time_record
from muarc.io.safe_output import (
    check_output_dir,
    check_output_file,
    staged_output_dir,
    write_bytes_atomic,
    write_text_atomic,
)

__all__ = [
    "FORMAT_VERSION",
    "DataFileError",
    "FRFData",
    "IOFormatError",
    "ModelFile",
    "ModelFileError",
    "OutputExistsError",
    "TimeRecord",
    "as_frf_data",
    "check_output_dir",
    "check_output_file",
    "file_digest",
    "load_model",
    "provenance",
    "read_frf",
    "read_time_record",
    "save_model",
    "staged_output_dir",
    "system_from_dict",
    "system_to_dict",
    "write_bytes_atomic",
    "write_frf",
    "write_text_atomic",
    "write_time_record",
]
