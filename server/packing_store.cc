// packing_store.cc: see packing_store.h.
#include "server/packing_store.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <vector>

#include "api/file_io.h"
#include "api/packing_io.h"
#include "api/packing_source.h"

namespace server {

using nlohmann::json;
namespace fs = std::filesystem;

PackingStore::PackingStore(std::string dir, std::uint64_t max_bytes, long long max_grains)
    : dir_(std::move(dir)), max_bytes_(max_bytes), max_grains_(max_grains) {
  api::make_dirs(dir_);
}

std::string PackingStore::csv_path(const std::string& id) const {
  return (fs::path(dir_) / (id + ".csv")).string();
}

PackingStore::Saved PackingStore::save(const std::string& csv) {
  Saved out;
  if (csv.size() > max_bytes_) {
    out.status = 413;
    out.error = "the packing has " + std::to_string(csv.size()) + " bytes; this daemon accepts " +
                "at most " + std::to_string(max_bytes_) + " (demd --max-packing-bytes)";
    return out;
  }
  api::Packing p;
  std::string err;
  if (!api::parse_packing_csv(csv, "packing", &p, &err)) {
    out.status = 422;
    out.error = err;
    return out;
  }
  if (static_cast<long long>(p.size()) > max_grains_) {
    out.status = 422;
    out.error = "the packing has " + std::to_string(p.size()) + " grains; this daemon runs jobs " +
                "of at most " + std::to_string(max_grains_) + " (demd --max-particles)";
    return out;
  }
  const std::string id = api::fnv1a_hex(csv);
  const std::string path = csv_path(id);
  std::lock_guard<std::mutex> lock(mu_);
  std::string have;
  if (api::read_file(path, &have)) {
    if (have != csv) {
      out.status = 409;
      out.error = "another packing with the same hash " + id + " is stored; change a byte " +
                  "(a comment line) and upload again";
      return out;
    }
    if (auto i = info(id)) {
      out.status = 200;
      out.info = *i;
      return out;
    }
  }
  auto bounds = [](const std::vector<double>& v) {
    auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return json::array({*lo, *hi});
  };
  const double now = std::chrono::duration<double>(
                         std::chrono::system_clock::now().time_since_epoch()).count();
  json meta = {{"id", "upload:" + id},
               {"grains", p.size()},
               {"bytes", csv.size()},
               {"created_at", std::floor(now)},
               {"bounds_m", {{"x", bounds(p.x)}, {"y", bounds(p.y)}, {"z", bounds(p.z)},
                             {"r", bounds(p.r)}}}};
  if (!api::write_atomic(path, csv) ||
      !api::write_atomic((fs::path(dir_) / (id + ".json")).string(), meta.dump())) {
    out.status = 507;
    out.error = "the packing could not be stored (disk full, or the data folder not writable)";
    std::error_code ec;
    fs::remove(path, ec);
    return out;
  }
  out.status = 201;
  out.info = meta;
  return out;
}

std::optional<json> PackingStore::info(const std::string& id) const {
  if (!api::is_upload_id(id)) return std::nullopt;
  std::string text;
  if (!api::read_file((fs::path(dir_) / (id + ".json")).string(), &text)) return std::nullopt;
  json j = json::parse(text, nullptr, false);
  if (!j.is_object()) return std::nullopt;
  return j;
}

json PackingStore::list() const {
  std::vector<json> all;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    const fs::path& p = e.path();
    if (p.extension() != ".json") continue;
    if (auto i = info(p.stem().string())) all.push_back(*i);
  }
  std::sort(all.begin(), all.end(), [](const json& a, const json& b) {
    return a.value("created_at", 0.0) > b.value("created_at", 0.0);
  });
  return json(all);
}

bool PackingStore::remove(const std::string& id) {
  if (!api::is_upload_id(id)) return false;
  std::lock_guard<std::mutex> lock(mu_);
  std::error_code ec;
  bool had = fs::remove(fs::path(dir_) / (id + ".json"), ec);
  had = fs::remove(csv_path(id), ec) || had;
  return had;
}

}  // namespace server
