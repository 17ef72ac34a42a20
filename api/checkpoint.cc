// checkpoint.cc: see checkpoint.h.
#include "api/checkpoint.h"

#include <cstdint>
#include <cstring>

#include "api/file_io.h"

namespace api {

std::string encode_checkpoint(const Checkpoint& c) {
  auto bytes = [](const std::vector<double>& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  };
  const FrameBaseline& b = c.baseline;
  const std::string m = c.meta.dump();
  const uint64_t sizes[5] = {m.size(), c.state.size(), b.rot_ref.size(), b.prev_x.size(),
                             b.prev_y.size()};
  std::string out(reinterpret_cast<const char*>(sizes), sizeof sizes);
  out += m + c.state + bytes(b.rot_ref) + bytes(b.prev_x) + bytes(b.prev_y);
  return out;
}

bool write_checkpoint(const std::string& path, const Checkpoint& c) {
  return write_atomic(path, encode_checkpoint(c));
}

bool decode_checkpoint(const std::string& in, Checkpoint* c) {
  uint64_t sizes[5];
  if (in.size() < sizeof sizes) return false;
  std::memcpy(sizes, in.data(), sizeof sizes);
  std::size_t pos = sizeof sizes;
  const uint64_t need = sizes[0] + sizes[1] + 8 * (sizes[2] + sizes[3] + sizes[4]);
  if (in.size() != pos + need) return false;
  c->meta = nlohmann::json::parse(in.substr(pos, sizes[0]), nullptr, false);
  if (c->meta.is_discarded()) return false;
  pos += sizes[0];
  c->state = in.substr(pos, sizes[1]);
  pos += sizes[1];
  auto take = [&](std::vector<double>& v, uint64_t n) {
    v.resize(n);
    if (n > 0) std::memcpy(v.data(), in.data() + pos, n * 8);  // an empty vector's data() may be null
    pos += n * 8;
  };
  take(c->baseline.rot_ref, sizes[2]);
  take(c->baseline.prev_x, sizes[3]);
  take(c->baseline.prev_y, sizes[4]);
  return true;
}

bool read_checkpoint(const std::string& path, Checkpoint* c) {
  std::string in;
  return read_file(path, &in) && decode_checkpoint(in, c);
}

}  // namespace api
