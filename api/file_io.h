// file_io.h: the file helpers shared by the run loop, the packing sources and the daemon:
// folders, atomic writes, whole-file reads, one sync of a folder's file system, and a bounded
// read of a regular file that a request may name.
#pragma once
#include <cstdint>
#include <string>

namespace api {

// Creates `path` and its parents (mkdir -p); false if one cannot be made.
bool make_dirs(const std::string& path);

// Writes a file atomically: to NAME.tmp, flushed (and synced unless `sync` is false: the caller
// then syncs the file system before it relies on the file, sync_file_system), then renamed over
// NAME, so that a crash never leaves a half-written file where a good one was. A failed write
// leaves no NAME.tmp behind.
bool write_atomic(const std::string& path, const std::string& data, bool sync = true);

// The same for a file that several writers (threads or processes) may write at once: each
// writes its own temporary file in NAME's folder (NAME.tmp-XXXXXX, mkstemp), synced, then renamed
// over NAME, so NAME always holds one writer's whole data; the last rename wins.
bool write_atomic_shared(const std::string& path, const std::string& data);

// Reads a whole file into *out; false if it cannot be opened or read.
bool read_file(const std::string& path, std::string* out);

// Makes every file written without its own fsync durable: one syncfs(2) of the file system
// that holds `dir` (sync(2) where that fails).
void sync_file_system(const std::string& dir);

// Reads a file that an untrusted request named, safely: opened without following a final
// symbolic link and without blocking (a FIFO or a device never stalls the caller), refused
// unless it is a regular file of at most max_bytes. On failure *err says why in words that
// quote nothing of the file's content (the path, "not a regular file", the size and the cap).
bool read_regular_file(const std::string& path, std::uint64_t max_bytes, std::string* out,
                       std::string* err);

// True when path names a regular file (after links) of at most max_bytes; else *err says why.
bool check_regular_file(const std::string& path, std::uint64_t max_bytes, std::string* err);

// FNV-1a, 64 bit, as 16 hex digits: stable across builds and runs (std::hash is not promised to
// be). Names an upload by its content and tells idempotent submissions apart; not a defence
// against a chosen collision (the packing store compares the bytes).
std::string fnv1a_hex(const std::string& bytes);

}  // namespace api
