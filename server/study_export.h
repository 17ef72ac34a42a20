// study_export.h: a study's table (study_aggregate.h) as CSV text and as an HDF5 file image.
//
// CSV: one header row, each column's name with its unit in brackets where known
// ("K_max [-]", "/params/wall_velocity [m/s]"), then one row per member; an absent value is an
// empty cell; a cell holding a comma, quote or line break is quoted (RFC 4180).
//
// HDF5: the group /table holds one dataset per column, in column order (the group tracks
// creation order): numbers as float64 (NaN where absent), text as fixed-length UTF-8 strings
// (the job id, the state, varied values that are not numbers, as JSON text). A dataset is named
// after its column with a pointer's "/" written "." and the leading one dropped
// ("params.wall_velocity"); its attributes give the column's "name", "units" and "kind". The
// file's attributes give "format" ("demd-study-table"), "study_id" and "study_name".
//
// Threads: pure functions; the HDF5 one takes the process-wide HDF5 lock (api/hdf5_io.h).
#pragma once
#include <string>

#include "server/study_aggregate.h"

namespace server::study {

std::string table_csv(const Table& t);

// The bytes of an HDF5 file holding the table (built in memory, no file is written). Throws
// std::runtime_error when the HDF5 library fails.
std::string table_h5(const Table& t, const std::string& study_id, const std::string& study_name);

// The dataset name of a column in table_h5.
std::string h5_column_name(const std::string& column);

}  // namespace server::study
