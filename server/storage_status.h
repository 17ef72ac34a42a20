// storage_status.h: whether the daemon's data folder takes writes, as its storage monitor last
// found it (daemon.cc): the free space of its file system against the daemon's floor, and the job
// database's own write faults (job_store.h). The API refuses new work with 507 while it does
// not, health reports it, and the queue starts no job until it does again.
//
// Threads: any; set() by the monitor, get() by HTTP and worker threads.
#pragma once
#include <sys/statvfs.h>

#include <cstdint>
#include <mutex>
#include <string>

namespace server {

struct Storage {
  bool ok = true;               // new jobs may be accepted and started
  std::string why;              // when !ok: what is wrong, for an operator
  bool disk_full = false;
  bool read_only = false;       // the job database is open read-only
  std::uint64_t free_bytes = 0; // of the data folder's file system [bytes]
  std::uint64_t min_free_bytes = 0;
  std::uint64_t data_bytes = 0; // of every file under the data folder [bytes]
  std::size_t unsaved = 0;      // job records waiting to be written
};

// Free space of the file system holding `dir` for an unprivileged writer [bytes]; 0 when it
// cannot be read.
inline std::uint64_t free_bytes(const std::string& dir) {
  struct statvfs v {};
  if (statvfs(dir.c_str(), &v) != 0) return 0;
  return static_cast<std::uint64_t>(v.f_bavail) * v.f_frsize;
}

// What an operator reads when the disk is the reason.
inline std::string disk_full_message(std::uint64_t free, std::uint64_t floor) {
  return "the data folder's disk is full: " + std::to_string(free) + " bytes free, below the " +
         std::to_string(floor) + " the daemon keeps (demd --min-free-bytes)";
}

class StorageStatus {
 public:
  void set(Storage s) {
    std::lock_guard<std::mutex> lock(mu_);
    s_ = std::move(s);
  }
  Storage get() const {
    std::lock_guard<std::mutex> lock(mu_);
    return s_;
  }

 private:
  mutable std::mutex mu_;
  Storage s_;
};

}  // namespace server
