// packing_store.h: packings uploaded to the daemon (POST /api/v1/packings), kept as
// DATA/packings/ID.csv with ID.json beside it ({"id", "grains", "bytes", "created_at",
// "bounds_m"}). ID is the FNV-1a hash of the CSV's bytes, so the same file uploaded twice is one
// upload; a job names it as params.packing "upload:ID" (api/packing_source.h).
//
// Threads: every method may be called from any thread.
#pragma once
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace server {

class PackingStore {
 public:
  PackingStore(std::string dir, std::uint64_t max_bytes, long long max_grains);

  struct Saved {
    int status = 0;           // 201 new, 200 the same bytes already stored, else an HTTP error
    std::string error;        // when status >= 400: what is wrong (the parser's message)
    nlohmann::json info;      // the upload's metadata when stored
  };
  // Parses the CSV (api::parse_packing_csv) and stores it. Errors: 413 larger than max_bytes,
  // 422 not a valid packing or more grains than max_grains, 409 a different file with the same
  // hash, 507 the disk refused the write.
  Saved save(const std::string& csv);

  std::optional<nlohmann::json> info(const std::string& id) const;  // nullopt: no such upload
  nlohmann::json list() const;                                        // newest first
  bool remove(const std::string& id);                                 // false: no such upload
  std::string csv_path(const std::string& id) const;
  const std::string& dir() const { return dir_; }
  std::uint64_t max_bytes() const { return max_bytes_; }

 private:
  const std::string dir_;
  const std::uint64_t max_bytes_;
  const long long max_grains_;
  mutable std::mutex mu_;  // one writer at a time: two uploads of one file share a temp name
};

}  // namespace server
