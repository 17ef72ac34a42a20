// state_io.cc: a flat little-endian dump of every array, prefixed by its length.
#include "core/state_io.h"

#include <cstring>
#include <functional>

namespace dem {
namespace {

constexpr uint64_t kMagic = 0x64656d6473743032ull;   // "demdst02"
constexpr uint64_t kLegacy1 = 0x64656d6473743031ull;  // "demdst01", still read

// kLegacy: the "demdst01" layout, which also holds the pair incidence lists and all per-pair
// torques; they are read into scratch and dropped (the step does not use them), so that a
// checkpoint in that layout still resumes
template <bool kLegacy = false, class F>
void visit(State& s, F f) {
  f(&s.time); f(&s.step); f(&s.dt); f(&s.skin); f(&s.rebuilds); f(&s.max_disp2);
  f(&s.max_overlap_ratio); f(&s.contacts);
  for (auto* v : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz, &s.qw, &s.qx, &s.qy,
                  &s.qz, &s.rot_z, &s.fx, &s.fy, &s.fz, &s.tx, &s.ty, &s.tz, &s.wall_dx, &s.wall_dy,
                  &s.wall_dz, &s.wall_vx, &s.wall_vy, &s.wall_vz, &s.wall_fx, &s.wall_fy, &s.wall_fz,
                  &s.x_ref, &s.y_ref, &s.z_ref, &s.wall_ref})
    f(v);
  PairList& p = s.pairs;
  for (auto* v : {&p.i, &p.j}) f(v);
  std::vector<uint32_t> inc_off, inc;
  std::vector<double> t[6];
  if (kLegacy) { f(&inc_off); f(&inc); }
  for (auto* v : {&p.fs_x, &p.fs_y, &p.fs_z, &p.m_x, &p.m_y, &p.m_z, &p.m_tw, &p.n_x, &p.n_y, &p.n_z,
                  &p.f_x, &p.f_y, &p.f_z})
    f(v);
  if (kLegacy)
    for (auto& v : t) f(&v);
  f(&p.fn);
  WallPairList& w = s.wall_pairs;
  for (auto* v : {&w.g, &w.w, &w.off}) f(v);
  for (auto* v : {&w.fs_x, &w.fs_y, &w.fs_z, &w.m_x, &w.m_y, &w.m_z, &w.m_tw, &w.n_x, &w.n_y, &w.n_z,
                  &w.f_x, &w.f_y, &w.f_z, &w.fn})
    f(v);
}

struct Writer {
  std::string out;
  template <class T> void operator()(T* v) {
    out.append(reinterpret_cast<const char*>(v), sizeof(T));
  }
  template <class T> void operator()(std::vector<T>* v) {
    uint64_t n = v->size();
    out.append(reinterpret_cast<const char*>(&n), sizeof n);
    out.append(reinterpret_cast<const char*>(v->data()), n * sizeof(T));
  }
};

struct Reader {
  const std::string& in;
  std::size_t pos = 0;
  bool ok = true;
  bool take(void* dst, std::size_t n) {
    if (!ok || pos + n > in.size()) return ok = false;
    if (n > 0) std::memcpy(dst, in.data() + pos, n);  // an empty vector's data() may be null
    pos += n;
    return true;
  }
  template <class T> void operator()(T* v) { take(v, sizeof(T)); }
  template <class T> void operator()(std::vector<T>* v) {
    uint64_t n = 0;
    if (!take(&n, sizeof n) || n > (in.size() - pos) / sizeof(T)) { ok = false; return; }
    v->resize(n);
    take(v->data(), n * sizeof(T));
  }
};

}  // namespace

std::string serialize_state(const State& s) {
  Writer w;
  uint64_t magic = kMagic;
  w(&magic);
  visit(const_cast<State&>(s), std::ref(w));
  return w.out;
}

bool deserialize_state(const std::string& bytes, State& s) {
  Reader r{bytes};
  uint64_t magic = 0;
  r(&magic);
  if (magic == kMagic) visit(s, std::ref(r));
  else if (magic == kLegacy1) visit<true>(s, std::ref(r));
  else return false;
  // the per-pair constants are derived from the model, not stored: the next step refills them
  s.pairs.kn.clear();
  s.pairs.inv_rmin.clear();
  s.pairs.ra.clear();
  s.pairs.rb.clear();
  s.pairs.in_off.clear();
  s.pairs.in_k.clear();
  s.pairs.kn_model = 0;
  s.pairs.part_threads = 0;  // and so is the threads' division
  return r.ok && r.pos == bytes.size();
}

}  // namespace dem
