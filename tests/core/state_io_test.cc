// state_io_test.cc: checkpoints restore the exact state, in this layout and in the older one.
#include "core/state_io.h"

#include <gtest/gtest.h>

#include <cstring>

#include "core/neighbor_list.h"
#include "test_scenes.h"

namespace dem {
namespace {

using testing::dense_box;

// The "demdst01" checkpoint layout: the same fields plus the pair incidence lists (after i, j)
// and six per-pair torque arrays (after f_z), here written empty and full, as files in that
// layout have them.
std::string legacy_v1(const State& s0) {
  State s = s0;
  std::string out;
  auto scalar = [&](const auto& v) { out.append(reinterpret_cast<const char*>(&v), sizeof v); };
  auto vec = [&](const auto& v) {
    const uint64_t n = v.size();
    scalar(n);
    out.append(reinterpret_cast<const char*>(v.data()), n * sizeof(v[0]));
  };
  scalar(uint64_t{0x64656d6473743031ull});
  scalar(s.time); scalar(s.step); scalar(s.dt); scalar(s.skin); scalar(s.rebuilds);
  scalar(s.max_disp2); scalar(s.max_overlap_ratio); scalar(s.contacts);
  for (auto* v : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz, &s.qw, &s.qx, &s.qy,
                  &s.qz, &s.rot_z, &s.fx, &s.fy, &s.fz, &s.tx, &s.ty, &s.tz, &s.wall_dx, &s.wall_dy,
                  &s.wall_dz, &s.wall_vx, &s.wall_vy, &s.wall_vz, &s.wall_fx, &s.wall_fy, &s.wall_fz,
                  &s.x_ref, &s.y_ref, &s.z_ref, &s.wall_ref})
    vec(*v);
  PairList& p = s.pairs;
  vec(p.i); vec(p.j);
  vec(std::vector<uint32_t>(p.size() + 1, 0)); vec(std::vector<uint32_t>(2 * p.size(), 7));
  for (auto* v : {&p.fs_x, &p.fs_y, &p.fs_z, &p.m_x, &p.m_y, &p.m_z, &p.m_tw, &p.n_x, &p.n_y, &p.n_z,
                  &p.f_x, &p.f_y, &p.f_z})
    vec(*v);
  for (int k = 0; k < 6; ++k) vec(std::vector<double>(p.size(), 1.5));
  vec(p.fn);
  WallPairList& w = s.wall_pairs;
  vec(w.g); vec(w.w); vec(w.off);
  for (auto* v : {&w.fs_x, &w.fs_y, &w.fs_z, &w.m_x, &w.m_y, &w.m_z, &w.m_tw, &w.n_x, &w.n_y, &w.n_z,
                  &w.f_x, &w.f_y, &w.f_z, &w.fn})
    vec(*v);
  return out;
}

// a settled dense layer, stepped on two threads so that the lists, history and the threads'
// division are all in use
void prepared(Model& m, State& s) {
  ASSERT_NO_FATAL_FAILURE(dense_box(m, s, 400, true));
  m.numerics.threads = 2;
  m.numerics.rolling = true;
  for (int k = 0; k < 300; ++k) step(m, s);
  ASSERT_GT(s.contacts, 100);
}

// The state read back from `bytes` equals the original a, and both step on alike for 300 steps.
void expect_restores_and_continues(const Model& m, State a, const std::string& bytes) {
  State b;
  ASSERT_TRUE(deserialize_state(bytes, b));
  EXPECT_EQ(state_hash(b), state_hash(a));
  EXPECT_EQ(b.pairs.size(), a.pairs.size());
  for (int k = 0; k < 300; ++k) { step(m, a); step(m, b); }
  EXPECT_EQ(state_hash(b), state_hash(a));
  EXPECT_EQ(b.step, a.step);
}

TEST(StateIo, RestoredStateStepsBitwiseLikeTheOriginal) {
  Model m;
  State a;
  ASSERT_NO_FATAL_FAILURE(prepared(m, a));
  ASSERT_NO_FATAL_FAILURE(expect_restores_and_continues(m, a, serialize_state(a)));
}

TEST(StateIo, ReadsTheOlderLayoutAndContinuesTheRun) {
  // the dropped torques (1.5 in the file) are not used: the runs stay bitwise equal
  Model m;
  State a;
  ASSERT_NO_FATAL_FAILURE(prepared(m, a));
  ASSERT_NO_FATAL_FAILURE(expect_restores_and_continues(m, a, legacy_v1(a)));
}

TEST(StateIo, RejectsForeignTruncatedAndPaddedBytes) {
  Model m;
  State a;
  ASSERT_NO_FATAL_FAILURE(prepared(m, a));
  const std::string bytes = serialize_state(a);
  State b;
  EXPECT_FALSE(deserialize_state("", b));
  EXPECT_FALSE(deserialize_state(bytes.substr(0, bytes.size() / 2), b));
  EXPECT_FALSE(deserialize_state(bytes + "x", b));
  std::string other = bytes;
  other[7] = 'Z';  // an unknown magic
  EXPECT_FALSE(deserialize_state(other, b));
  // a length field that claims more than the file holds
  std::string huge = bytes;
  const uint64_t big = ~uint64_t{0} / 16;
  std::memcpy(&huge[8 + 8 * 8], &big, sizeof big);  // after the magic and 8 scalars: the length of x
  EXPECT_FALSE(deserialize_state(huge, b));
}

}  // namespace
}  // namespace dem
