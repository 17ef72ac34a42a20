// file_io.h: the job folder's file helpers: folders, atomic writes, reads, and one sync of the
// folder's file system.
#pragma once
#include <string>

namespace api {

// Creates `path` and its parents (mkdir -p); false if one cannot be made.
bool make_dirs(const std::string& path);

// Writes a file atomically: to NAME.tmp, flushed (and synced unless `sync` is false: the caller
// then syncs the file system before it relies on the file, sync_file_system), then renamed over
// NAME, so that a crash never leaves a half-written file where a good one was.
bool write_atomic(const std::string& path, const std::string& data, bool sync = true);

// Reads a whole file into *out; false if it cannot be opened.
bool read_file(const std::string& path, std::string* out);

// Makes every file written without its own fsync durable: one syncfs(2) of the file system
// that holds `dir` (sync(2) where that fails).
void sync_file_system(const std::string& dir);

}  // namespace api
