// result_file_test.cc: ResultWriter / readers: round trip, HDF5 layout (datasets, shapes, units),
// XDMF well-formedness and consistency with the HDF5 file, atomic writes.
#include "api/hdf5_io.h"
#include "api/result_file.h"
#include "tests/common/temp_dir.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <functional>
#include <set>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace {

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

dem::Frame make_frame(int index, std::size_t n, std::size_t nc) {
  dem::Frame f;
  f.index = index;
  f.step = 1000 * (index + 1);
  f.time = 0.5 * (index + 1);
  f.u_over_h = 0.01 * (index + 1);
  f.layer_depth = 0.002;
  for (std::size_t k = 0; k < n; ++k) {
    double t = static_cast<double>(k) + 0.1 * index;
    f.id.push_back(static_cast<uint32_t>(10 + k));
    f.x.push_back(0.01 * t);
    f.y.push_back(0.02 * std::sin(t));
    f.r.push_back(0.001 + 0.0001 * static_cast<double>(k % 3));
    f.vx.push_back(0.1 * t);
    f.vy.push_back(-0.1 * t);
    f.omega_deg.push_back(-60 + 10.0 * static_cast<double>(k));
    f.dx.push_back(1e-5 * t);
    f.dy.push_back(-2e-5 * t);
  }
  for (std::size_t c = 0; c < nc; ++c) {
    f.ci.push_back(static_cast<uint32_t>(c % n));
    f.cj.push_back(static_cast<uint32_t>((c + 1) % n));
    f.fn.push_back(1.0 + static_cast<double>(c));
    f.fx.push_back(0.5 * static_cast<double>(c));
    f.fy.push_back(-0.25 * static_cast<double>(c));
  }
  return f;
}

api::FrameExtras make_extras(const dem::Frame& f) {
  api::FrameExtras e;
  api::GridField rot{"rotation", "deg", 3, 2, {0.0, -0.01}, {0.01, 0.005}, {}};
  for (int k = 0; k < 6; ++k) rot.values.push_back(k * 1.5 + f.index);
  api::GridField vr{"void_ratio", "1", 4, 3, {0.001, 0.002}, {0.002, 0.003}, {}};
  for (int k = 0; k < 12; ++k) vr.values.push_back(0.1 + 0.01 * k);
  e.grids = {rot, vr};
  for (std::size_t k = 0; k < f.size(); ++k) e.chain_id.push_back(k % 2 ? -1 : static_cast<int>(k));
  e.vortices_json = R"([{"x":0.01,"y":0.0,"diameter":0.004,"sense":"cw"}])";
  e.shear_json = R"([{"y":0.0,"width":0.003}])";
  return e;
}

api::ResultSeries make_series() {
  api::ResultSeries s;
  s.names = {"u_over_h", "K", "contacts"};
  s.units = {"1", "1", "1"};
  s.columns = {{0, 0.01, 0.02, 0.03}, {0.4, 0.45, 0.5, 0.48}, {30, 29, 31, 28}};
  return s;
}

const char* kJob = R"({"name":"test","grains":5})";
const char* kSummary = R"({"steps":2000,"particles":5})";

// Writes the standard two-frame test result into dir/result.h5.
std::string write_standard(const std::string& dir, std::vector<dem::Frame>* frames = nullptr) {
  std::string path = dir + "/result.h5";
  api::ResultWriter w;
  std::string err;
  EXPECT_TRUE(w.open(path, &err)) << err;
  w.write_job(kJob);
  w.write_series(make_series());
  std::vector<dem::Frame> fs = {make_frame(0, 5, 6), make_frame(1, 5, 4)};
  for (const auto& f : fs) w.write_frame(f, make_extras(f));
  w.write_summary(kSummary);
  EXPECT_TRUE(w.ok()) << w.error();
  EXPECT_TRUE(w.close(&err)) << err;
  if (frames) *frames = fs;
  return path;
}

// --- minimal HDF5 inspection helpers ---

struct H5File {
  hid_t id;
  explicit H5File(const std::string& p) : id(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {}
  ~H5File() {
    if (id >= 0) H5Fclose(id);
  }
};

bool path_exists(hid_t f, const std::string& path) {
  // H5Lexists needs every intermediate link to exist: check each prefix.
  std::string cur;
  std::size_t pos = 1;
  while (pos <= path.size()) {
    std::size_t next = path.find('/', pos);
    if (next == std::string::npos) next = path.size();
    cur = path.substr(0, next);
    if (H5Lexists(f, cur.c_str(), H5P_DEFAULT) <= 0) return false;
    pos = next + 1;
  }
  return true;
}

std::vector<hsize_t> dims_of(hid_t f, const std::string& path) {
  hid_t ds = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (ds < 0) return {};
  hid_t sp = H5Dget_space(ds);
  int rank = H5Sget_simple_extent_ndims(sp);
  std::vector<hsize_t> d(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(sp, d.data(), nullptr);
  H5Sclose(sp);
  H5Dclose(ds);
  return d;
}

std::string str_attr(hid_t f, const std::string& obj, const char* name) {
  if (H5Aexists_by_name(f, obj.c_str(), name, H5P_DEFAULT) <= 0) return "<missing>";
  hid_t a = H5Aopen_by_name(f, obj.c_str(), name, H5P_DEFAULT, H5P_DEFAULT);
  hid_t t = H5Aget_type(a);
  std::string buf(H5Tget_size(t), '\0');
  H5Aread(a, t, buf.data());
  H5Tclose(t);
  H5Aclose(a);
  buf.resize(std::strlen(buf.c_str()));
  return buf;
}

std::vector<double> dbl_attr(hid_t f, const std::string& obj, const char* name) {
  if (H5Aexists_by_name(f, obj.c_str(), name, H5P_DEFAULT) <= 0) return {};
  hid_t a = H5Aopen_by_name(f, obj.c_str(), name, H5P_DEFAULT, H5P_DEFAULT);
  hid_t sp = H5Aget_space(a);
  std::vector<double> v(H5Sget_simple_extent_npoints(sp));
  H5Aread(a, H5T_NATIVE_DOUBLE, v.data());
  H5Sclose(sp);
  H5Aclose(a);
  return v;
}

// --- minimal XML parser (enough to check well-formedness of the XDMF we write) ---

struct XmlNode {
  std::string name, text;
  std::map<std::string, std::string> attrs;
  std::vector<std::unique_ptr<XmlNode>> children;
};

class XmlParser {
 public:
  explicit XmlParser(const std::string& s) : s_(s) {}
  std::unique_ptr<XmlNode> parse(std::string* err) {
    try {
      skip_prolog();
      auto root = element();
      skip_ws();
      while (starts("<!--")) {
        comment();
        skip_ws();
      }
      if (p_ != s_.size()) throw std::string("trailing content after the root element");
      return root;
    } catch (const std::string& e) {
      *err = e + " at offset " + std::to_string(p_);
      return nullptr;
    }
  }

 private:
  bool starts(const char* t) const { return s_.compare(p_, std::strlen(t), t) == 0; }
  void skip_ws() {
    while (p_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[p_]))) ++p_;
  }
  void expect(const char* t) {
    if (!starts(t)) throw std::string("expected '") + t + "'";
    p_ += std::strlen(t);
  }
  void comment() {
    std::size_t e = s_.find("-->", p_);
    if (e == std::string::npos) throw std::string("unterminated comment");
    p_ = e + 3;
  }
  void skip_prolog() {
    skip_ws();
    if (starts("<?xml")) {
      std::size_t e = s_.find("?>", p_);
      if (e == std::string::npos) throw std::string("unterminated XML declaration");
      p_ = e + 2;
    }
    for (;;) {
      skip_ws();
      if (starts("<!--")) {
        comment();
      } else if (starts("<!DOCTYPE")) {
        int depth = 0;
        for (; p_ < s_.size(); ++p_) {
          if (s_[p_] == '[') ++depth;
          if (s_[p_] == ']') --depth;
          if (s_[p_] == '>' && depth == 0) break;
        }
        if (p_ >= s_.size()) throw std::string("unterminated DOCTYPE");
        ++p_;
      } else {
        break;
      }
    }
  }
  std::string name() {
    std::size_t b = p_;
    while (p_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[p_])) || s_[p_] == '_' ||
                              s_[p_] == ':' || s_[p_] == '-' || s_[p_] == '.'))
      ++p_;
    if (b == p_) throw std::string("expected a name");
    return s_.substr(b, p_ - b);
  }
  std::string unescape(const std::string& t) {
    std::string out;
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (t[k] == '<') throw std::string("raw '<' in text");
      if (t[k] != '&') {
        out += t[k];
        continue;
      }
      std::size_t e = t.find(';', k);
      if (e == std::string::npos) throw std::string("bad entity");
      std::string ent = t.substr(k + 1, e - k - 1);
      if (ent == "amp") out += '&';
      else if (ent == "lt") out += '<';
      else if (ent == "gt") out += '>';
      else if (ent == "quot") out += '"';
      else if (ent == "apos") out += '\'';
      else throw std::string("unknown entity &") + ent + ";";
      k = e;
    }
    return out;
  }
  std::unique_ptr<XmlNode> element() {
    expect("<");
    auto node = std::make_unique<XmlNode>();
    node->name = name();
    for (;;) {
      skip_ws();
      if (starts("/>")) {
        p_ += 2;
        return node;
      }
      if (starts(">")) {
        ++p_;
        break;
      }
      std::string an = name();
      skip_ws();
      expect("=");
      skip_ws();
      char q = p_ < s_.size() ? s_[p_] : 0;
      if (q != '"' && q != '\'') throw std::string("unquoted attribute ") + an;
      std::size_t e = s_.find(q, p_ + 1);
      if (e == std::string::npos) throw std::string("unterminated attribute ") + an;
      if (node->attrs.count(an)) throw std::string("duplicate attribute ") + an;
      node->attrs[an] = unescape(s_.substr(p_ + 1, e - p_ - 1));
      p_ = e + 1;
    }
    for (;;) {
      std::size_t lt = s_.find('<', p_);
      if (lt == std::string::npos) throw std::string("unterminated element ") + node->name;
      node->text += unescape(s_.substr(p_, lt - p_));
      p_ = lt;
      if (starts("<!--")) {
        comment();
      } else if (starts("</")) {
        p_ += 2;
        std::string close = name();
        if (close != node->name)
          throw std::string("</") + close + "> closes <" + node->name + ">";
        skip_ws();
        expect(">");
        return node;
      } else {
        node->children.push_back(element());
      }
    }
  }
  const std::string& s_;
  std::size_t p_ = 0;
};

void collect(const XmlNode& n, const std::string& name, std::vector<const XmlNode*>* out) {
  if (n.name == name) out->push_back(&n);
  for (const auto& c : n.children) collect(*c, name, out);
}

std::string trim(const std::string& s) {
  std::size_t b = s.find_first_not_of(" \t\r\n"), e = s.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

using ResultFileTest = demd_test::TempDirTest;

}  // namespace

TEST_F(ResultFileTest, XdmfPathIsBesideWithSameStem) {
  EXPECT_EQ(api::xdmf_path_for("/a/b/result.h5"), "/a/b/result.xdmf");
  EXPECT_EQ(api::xdmf_path_for("result.h5"), "result.xdmf");
  EXPECT_EQ(api::xdmf_path_for("/a.d/result"), "/a.d/result.xdmf");
}

TEST_F(ResultFileTest, AtomicWriteNoFinalFileWhileOpenNoTmpAfterClose) {
  std::string path = dir_ + "/result.h5";
  api::ResultWriter w;
  std::string err;
  ASSERT_TRUE(w.open(path, &err)) << err;
  EXPECT_TRUE(w.is_open());
  dem::Frame f = make_frame(0, 4, 3);
  w.write_frame(f, make_extras(f));
  EXPECT_TRUE(exists(path + ".tmp"));
  EXPECT_FALSE(exists(path));
  EXPECT_FALSE(exists(dir_ + "/result.xdmf"));
  ASSERT_TRUE(w.close(&err)) << err;
  EXPECT_TRUE(exists(path));
  EXPECT_TRUE(exists(dir_ + "/result.xdmf"));
  EXPECT_FALSE(exists(path + ".tmp"));
  EXPECT_FALSE(exists(dir_ + "/result.xdmf.tmp"));
  EXPECT_FALSE(w.close(&err));  // second close
}

TEST_F(ResultFileTest, FailedOrAbandonedWriteKeepsThePreviousGoodFile) {
  std::string path = write_standard(dir_);
  std::string good_h5 = slurp(path), good_xdmf = slurp(dir_ + "/result.xdmf");
  {
    api::ResultWriter w;
    std::string err;
    ASSERT_TRUE(w.open(path, &err)) << err;
    dem::Frame f = make_frame(0, 4, 3);
    f.y.pop_back();  // inconsistent sizes
    w.write_frame(f, {});
    EXPECT_FALSE(w.ok());
    EXPECT_NE(w.error().find("y has 3 values, expected 4"), std::string::npos) << w.error();
    EXPECT_FALSE(w.close(&err));
    EXPECT_NE(err.find("write_frame 0"), std::string::npos) << err;
  }
  EXPECT_EQ(slurp(path), good_h5);
  EXPECT_EQ(slurp(dir_ + "/result.xdmf"), good_xdmf);
  EXPECT_FALSE(exists(path + ".tmp"));
  EXPECT_FALSE(exists(dir_ + "/result.xdmf.tmp"));
  {
    api::ResultWriter w;  // destroyed without close: as if the run crashed
    std::string err;
    ASSERT_TRUE(w.open(path, &err)) << err;
    w.write_job("{}");
  }
  EXPECT_EQ(slurp(path), good_h5);
  EXPECT_FALSE(exists(path + ".tmp"));
}

TEST_F(ResultFileTest, WriterRejectsBadInput) {
  std::string err;
  {
    api::ResultWriter w;
    EXPECT_FALSE(w.open(dir_ + "/no/such/dir/result.h5", &err));
    EXPECT_NE(err.find("cannot create"), std::string::npos) << err;
  }
  struct Case {
    const char* what;
    std::function<void(api::ResultWriter&)> act;
  };
  std::vector<Case> cases = {
      {"duplicate frame", [](api::ResultWriter& w) {
         dem::Frame f = make_frame(0, 3, 2);
         w.write_frame(f, {});
         w.write_frame(f, {});
       }},
      {"z size", [](api::ResultWriter& w) {
         dem::Frame f = make_frame(0, 3, 2);
         f.z = {0.1, 0.2};  // a 3D frame's z: one per grain
         w.write_frame(f, {});
       }},
      {"contact out of range", [](api::ResultWriter& w) {
         dem::Frame f = make_frame(0, 3, 2);
         f.cj[1] = 7;
         w.write_frame(f, {});
       }},
      {"grid size", [](api::ResultWriter& w) {
         dem::Frame f = make_frame(0, 3, 2);
         api::FrameExtras e = make_extras(f);
         e.grids[0].values.pop_back();
         w.write_frame(f, e);
       }},
      {"bad vortex json", [](api::ResultWriter& w) {
         dem::Frame f = make_frame(0, 3, 2);
         api::FrameExtras e;
         e.vortices_json = "[{";
         w.write_frame(f, e);
       }},
      {"series length", [](api::ResultWriter& w) {
         api::ResultSeries s = make_series();
         s.columns[2].pop_back();
         w.write_series(s);
       }},
      {"series name", [](api::ResultWriter& w) {
         api::ResultSeries s = make_series();
         s.names[1] = "a/b";
         w.write_series(s);
       }},
      {"job json", [](api::ResultWriter& w) { w.write_job("not json"); }},
  };
  for (const Case& c : cases) {
    api::ResultWriter w;
    std::string path = dir_ + "/bad.h5";
    ASSERT_TRUE(w.open(path, &err)) << err;
    c.act(w);
    EXPECT_FALSE(w.ok()) << c.what;
    EXPECT_FALSE(w.close(&err)) << c.what;
    EXPECT_FALSE(err.empty()) << c.what;
    EXPECT_FALSE(exists(path)) << c.what;
    EXPECT_FALSE(exists(path + ".tmp")) << c.what;
  }
}

TEST_F(ResultFileTest, RoundTripTwoFrames) {
  std::vector<dem::Frame> frames;
  std::string path = write_standard(dir_, &frames);
  std::string err;

  api::ResultSeries s;
  ASSERT_TRUE(api::read_result_series(path, &s, &err)) << err;
  api::ResultSeries want = make_series();
  EXPECT_EQ(s.names, want.names);  // creation order is kept
  EXPECT_EQ(s.units, want.units);
  EXPECT_EQ(s.columns, want.columns);

  EXPECT_EQ(api::read_job_json(path), kJob);
  EXPECT_EQ(api::read_summary_json(path), kSummary);

  std::vector<int> idx;
  ASSERT_TRUE(api::read_frame_indices(path, &idx, &err)) << err;
  EXPECT_EQ(idx, (std::vector<int>{0, 1}));

  for (int which : {0, 1, -1, -2}) {
    dem::Frame got;
    ASSERT_TRUE(api::read_frame(path, which, &got, &err)) << err;
    const dem::Frame& f = frames[which == -1 ? 1 : which == -2 ? 0 : which];
    EXPECT_EQ(got.index, f.index);
    EXPECT_EQ(got.step, f.step);
    EXPECT_EQ(got.time, f.time);
    EXPECT_EQ(got.u_over_h, f.u_over_h);
    EXPECT_EQ(got.layer_depth, f.layer_depth);
    EXPECT_EQ(got.id, f.id);
    EXPECT_EQ(got.x, f.x);
    EXPECT_EQ(got.y, f.y);
    EXPECT_EQ(got.r, f.r);
    EXPECT_EQ(got.vx, f.vx);
    EXPECT_EQ(got.vy, f.vy);
    EXPECT_EQ(got.omega_deg, f.omega_deg);
    EXPECT_EQ(got.dx, f.dx);
    EXPECT_EQ(got.dy, f.dy);
    EXPECT_EQ(got.ci, f.ci);
    EXPECT_EQ(got.cj, f.cj);
    EXPECT_EQ(got.fn, f.fn);
    EXPECT_EQ(got.fx, f.fx);
    EXPECT_EQ(got.fy, f.fy);
  }

  api::FrameExtras ex;
  ASSERT_TRUE(api::read_frame_extras(path, 1, &ex, &err)) << err;
  api::FrameExtras want_ex = make_extras(frames[1]);
  ASSERT_EQ(ex.grids.size(), 2u);
  for (std::size_t g = 0; g < 2; ++g) {
    // grids come back in name order: rotation, void_ratio (= the order written here)
    EXPECT_EQ(ex.grids[g].name, want_ex.grids[g].name);
    EXPECT_EQ(ex.grids[g].units, want_ex.grids[g].units);
    EXPECT_EQ(ex.grids[g].nx, want_ex.grids[g].nx);
    EXPECT_EQ(ex.grids[g].ny, want_ex.grids[g].ny);
    EXPECT_EQ(ex.grids[g].origin[0], want_ex.grids[g].origin[0]);
    EXPECT_EQ(ex.grids[g].origin[1], want_ex.grids[g].origin[1]);
    EXPECT_EQ(ex.grids[g].spacing[0], want_ex.grids[g].spacing[0]);
    EXPECT_EQ(ex.grids[g].spacing[1], want_ex.grids[g].spacing[1]);
    EXPECT_EQ(ex.grids[g].values, want_ex.grids[g].values);
  }
  EXPECT_EQ(ex.chain_id, want_ex.chain_id);
  EXPECT_EQ(ex.vortices_json, want_ex.vortices_json);
  EXPECT_EQ(ex.shear_json, want_ex.shear_json);
  // strong was computed from fn > mean: frame 1 has fn = 1,2,3,4 (mean 2.5)
  EXPECT_EQ(ex.contact_strong, (std::vector<uint8_t>{0, 0, 1, 1}));

  dem::Frame none;
  EXPECT_FALSE(api::read_frame(path, 7, &none, &err));
  EXPECT_NE(err.find("no frame 7"), std::string::npos) << err;
}

TEST_F(ResultFileTest, LayoutDatasetsShapesAndUnits) {
  std::vector<dem::Frame> frames;
  std::string path = write_standard(dir_, &frames);
  H5File f(path);
  ASSERT_GE(f.id, 0);
  EXPECT_EQ(str_attr(f.id, "/", "format"), "demd-result");
  {
    hid_t a = H5Aopen_by_name(f.id, "/", "format_version", H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(a, 0);
    int v = 0;
    H5Aread(a, H5T_NATIVE_INT, &v);
    H5Aclose(a);
    EXPECT_EQ(v, 1);
  }
  for (const char* p : {"/job", "/summary"}) {
    EXPECT_TRUE(path_exists(f.id, p)) << p;
    EXPECT_EQ(str_attr(f.id, p, "units"), "json") << p;
  }
  for (const char* p : {"/series/u_over_h", "/series/K", "/series/contacts"}) {
    EXPECT_EQ(dims_of(f.id, p), (std::vector<hsize_t>{4})) << p;
    EXPECT_EQ(str_attr(f.id, p, "units"), "1") << p;
  }
  for (const dem::Frame& fr : frames) {
    char name[32];
    std::snprintf(name, sizeof name, "/frames/%06d", fr.index);
    const std::string g = name;
    const hsize_t n = fr.size(), nc = fr.ci.size();
    EXPECT_EQ(dbl_attr(f.id, g, "time"), (std::vector<double>{fr.time}));
    EXPECT_EQ(dbl_attr(f.id, g, "u_over_h"), (std::vector<double>{fr.u_over_h}));
    EXPECT_EQ(dbl_attr(f.id, g, "step"), (std::vector<double>{static_cast<double>(fr.step)}));
    struct D {
      const char* path;
      std::vector<hsize_t> dims;
      const char* units;
    };
    std::vector<D> want = {
        {"grains/id", {n}, "1"},          {"grains/x", {n}, "m"},
        {"grains/y", {n}, "m"},           {"grains/r", {n}, "m"},
        {"grains/vx", {n}, "m/s"},        {"grains/vy", {n}, "m/s"},
        {"grains/omega_deg", {n}, "deg"}, {"grains/dx", {n}, "m"},
        {"grains/dy", {n}, "m"},          {"grains/chain_id", {n}, "1"},
        {"grains/position", {n, 3}, "m"}, {"grains/velocity", {n, 3}, "m/s"},
        {"grains/displacement", {n, 3}, "m"}, {"grains/vertex", {n}, "1"},
        {"contacts/i", {nc}, "1"},        {"contacts/j", {nc}, "1"},
        {"contacts/fn", {nc}, "N"},       {"contacts/fx", {nc}, "N"},
        {"contacts/fy", {nc}, "N"},       {"contacts/strong", {nc}, "1"},
        {"contacts/ij", {nc, 2}, "1"},    {"contacts/force", {nc, 3}, "N"},
        {"grids/rotation", {2, 3}, "deg"}, {"grids/void_ratio", {3, 4}, "1"},
        {"vortices", {}, "json"},         {"shear_zones", {}, "json"},
    };
    for (const D& d : want) {
      std::string p = g + "/" + d.path;
      ASSERT_TRUE(path_exists(f.id, p)) << p;
      EXPECT_EQ(dims_of(f.id, p), d.dims) << p;
      EXPECT_EQ(str_attr(f.id, p, "units"), d.units) << p;
    }
    EXPECT_EQ(dbl_attr(f.id, g + "/grids/rotation", "origin"), (std::vector<double>{0.0, -0.01}));
    EXPECT_EQ(str_attr(f.id, g + "/grids/rotation", "centering"), "node");
    EXPECT_EQ(dbl_attr(f.id, g + "/grids/rotation", "spacing"),
              (std::vector<double>{0.01, 0.005}));
    // position = (x, y, 0)
    hid_t ds = H5Dopen2(f.id, (g + "/grains/position").c_str(), H5P_DEFAULT);
    std::vector<double> xyz(3 * n);
    H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, xyz.data());
    H5Dclose(ds);
    for (hsize_t k = 0; k < n; ++k) {
      EXPECT_EQ(xyz[3 * k], fr.x[k]);
      EXPECT_EQ(xyz[3 * k + 1], fr.y[k]);
      EXPECT_EQ(xyz[3 * k + 2], 0.0);
    }
    ds = H5Dopen2(f.id, (g + "/contacts/ij").c_str(), H5P_DEFAULT);
    std::vector<int> ij(2 * nc);
    H5Dread(ds, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, ij.data());
    H5Dclose(ds);
    for (hsize_t k = 0; k < nc; ++k) {
      EXPECT_EQ(ij[2 * k], static_cast<int>(fr.ci[k]));
      EXPECT_EQ(ij[2 * k + 1], static_cast<int>(fr.cj[k]));
    }
  }
}

TEST_F(ResultFileTest, XdmfIsWellFormedAndConsistentWithTheHdf5File) {
  std::vector<dem::Frame> frames;
  std::string path = write_standard(dir_, &frames);
  std::string xml = slurp(dir_ + "/result.xdmf");
  ASSERT_FALSE(xml.empty());
  EXPECT_NE(xml.find("<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>"), std::string::npos);
  std::string err;
  XmlParser parser(xml);
  std::unique_ptr<XmlNode> root = parser.parse(&err);
  ASSERT_TRUE(root) << err;
  EXPECT_EQ(root->name, "Xdmf");
  EXPECT_EQ(root->attrs["Version"], "3.0");
  ASSERT_EQ(root->children.size(), 1u);
  const XmlNode& domain = *root->children[0];
  EXPECT_EQ(domain.name, "Domain");
  ASSERT_EQ(domain.children.size(), 1u);
  const XmlNode& series = *domain.children[0];
  EXPECT_EQ(series.attrs.at("GridType"), "Collection");
  EXPECT_EQ(series.attrs.at("CollectionType"), "Temporal");
  ASSERT_EQ(series.children.size(), frames.size());

  std::vector<const XmlNode*> grids;
  collect(*root, "Grid", &grids);
  // 1 temporal + per frame: 1 spatial collection, grains, contacts, 2 grid fields
  EXPECT_EQ(grids.size(), 1 + frames.size() * 5);

  H5File f(path);
  ASSERT_GE(f.id, 0);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const XmlNode& fr = *series.children[k];
    EXPECT_EQ(fr.attrs.at("CollectionType"), "Spatial");
    std::vector<const XmlNode*> times;
    collect(fr, "Time", &times);
    ASSERT_EQ(times.size(), 1u);
    EXPECT_DOUBLE_EQ(std::stod(times[0]->attrs.at("Value")), frames[k].time);
    std::map<std::string, const XmlNode*> by_name;
    for (const auto& c : fr.children)
      if (c->name == "Grid") by_name[c->attrs.at("Name")] = c.get();
    ASSERT_TRUE(by_name.count("grains"));
    ASSERT_TRUE(by_name.count("contacts"));
    ASSERT_TRUE(by_name.count("rotation"));
    ASSERT_TRUE(by_name.count("void_ratio"));
    std::vector<const XmlNode*> topo;
    collect(*by_name["grains"], "Topology", &topo);
    ASSERT_EQ(topo.size(), 1u);
    EXPECT_EQ(topo[0]->attrs.at("TopologyType"), "Polyvertex");
    EXPECT_EQ(topo[0]->attrs.at("NumberOfElements"), std::to_string(frames[k].size()));
    topo.clear();
    collect(*by_name["contacts"], "Topology", &topo);
    ASSERT_EQ(topo.size(), 1u);
    EXPECT_EQ(topo[0]->attrs.at("TopologyType"), "Polyline");
    EXPECT_EQ(topo[0]->attrs.at("NodesPerElement"), "2");
    EXPECT_EQ(topo[0]->attrs.at("NumberOfElements"), std::to_string(frames[k].ci.size()));
    topo.clear();
    collect(*by_name["rotation"], "Topology", &topo);
    ASSERT_EQ(topo.size(), 1u);
    EXPECT_EQ(topo[0]->attrs.at("TopologyType"), "2DCoRectMesh");
    EXPECT_EQ(topo[0]->attrs.at("Dimensions"), "2 3");  // ny nx nodes (node-centred values)
    std::vector<const XmlNode*> geo;
    collect(*by_name["rotation"], "Geometry", &geo);
    ASSERT_EQ(geo.size(), 1u);
    EXPECT_EQ(geo[0]->attrs.at("GeometryType"), "ORIGIN_DXDY");
    ASSERT_EQ(geo[0]->children.size(), 2u);
    std::istringstream origin(geo[0]->children[0]->text), spacing(geo[0]->children[1]->text);
    double oy, ox, dy, dx;
    origin >> oy >> ox;
    spacing >> dy >> dx;
    EXPECT_EQ(ox, 0.0);
    EXPECT_EQ(oy, -0.01);
    EXPECT_EQ(dx, 0.01);
    EXPECT_EQ(dy, 0.005);
    std::vector<const XmlNode*> attrs;
    collect(*by_name["grains"], "Attribute", &attrs);
    std::set<std::string> names;
    for (const XmlNode* a : attrs) {
      names.insert(a->attrs.at("Name"));
      EXPECT_EQ(a->attrs.at("Center"), "Node");
    }
    for (const char* want : {"omega_deg", "r", "vx", "vy", "dx", "dy", "velocity", "displacement"})
      EXPECT_TRUE(names.count(want)) << want;
  }

  // Every heavy-data reference names the .h5 beside it, exists, and has the stated shape.
  std::vector<const XmlNode*> items;
  collect(*root, "DataItem", &items);
  int hdf_items = 0;
  for (const XmlNode* it : items) {
    if (it->attrs.count("Format") == 0 || it->attrs.at("Format") != "HDF") continue;
    ++hdf_items;
    std::string ref = trim(it->text);
    std::size_t colon = ref.find(':');
    ASSERT_NE(colon, std::string::npos) << ref;
    EXPECT_EQ(ref.substr(0, colon), "result.h5");
    std::string p = ref.substr(colon + 1);
    ASSERT_TRUE(path_exists(f.id, p)) << p;
    std::vector<hsize_t> dims = dims_of(f.id, p);
    std::ostringstream d;
    for (std::size_t k = 0; k < dims.size(); ++k) d << (k ? " " : "") << dims[k];
    EXPECT_EQ(it->attrs.at("Dimensions"), d.str()) << p;
  }
  // per frame: grains 1 topology + 1 geometry + 10 attributes; contacts 1 + 1 + 5; grids 2
  EXPECT_EQ(hdf_items, static_cast<int>(frames.size()) * (12 + 7 + 2));
}

TEST_F(ResultFileTest, KAndItsErrorAreAttributesOfTheFile) {
  const std::string path = dir_ + "/result.h5";
  api::ResultWriter w;
  std::string err;
  ASSERT_TRUE(w.open(path, &err)) << err;
  w.write_job(kJob);
  w.write_summary(R"({"K_max": 12.5, "K_residual": 8.25, "K_error": {"applies": true,
      "K_max": {"quasi_static": 8.5, "bias_pct": 47.1, "packing_scatter_pct": 29.4,
                "limit_uncertainty_pct": 5.0, "interval_95": [3.6, 13.4]},
      "K_residual": {"value": 8.25, "quasi_static": 5.8}}})");
  ASSERT_TRUE(w.close(&err)) << err;
  H5File f(path);
  ASSERT_GE(f.id, 0);
  auto attr = [&](const char* name) {
    std::vector<double> v;
    try {
      v = api::h5::read_attr_values<double>(f.id, name);
    } catch (const std::exception&) {
    }
    return v;
  };
  EXPECT_EQ(attr("K_max"), std::vector<double>{12.5});
  EXPECT_EQ(attr("K_max_quasi_static"), std::vector<double>{8.5});
  EXPECT_EQ(attr("K_max_bias_pct"), std::vector<double>{47.1});
  EXPECT_EQ(attr("K_max_packing_scatter_pct"), std::vector<double>{29.4});
  EXPECT_EQ(attr("K_max_limit_uncertainty_pct"), std::vector<double>{5.0});
  EXPECT_EQ(attr("K_max_interval_95"), (std::vector<double>{3.6, 13.4}));
  EXPECT_EQ(attr("K_residual"), std::vector<double>{8.25});
  EXPECT_EQ(attr("K_residual_quasi_static"), std::vector<double>{5.8});
  EXPECT_TRUE(attr("K_residual_interval_95").empty());
}

TEST_F(ResultFileTest, ThreeDimensionalFrameKeepsItsZ) {
  // a 3D model's frame carries z: written as grains/z and as the third column of
  // grains/position, and read back; a planar frame has none (and position's z is 0, above)
  std::string path = dir_ + "/r.h5";
  api::ResultWriter w;
  std::string err;
  ASSERT_TRUE(w.open(path, &err)) << err;
  dem::Frame f = make_frame(0, 5, 2);
  for (std::size_t k = 0; k < 5; ++k) f.z.push_back(0.003 * static_cast<double>(k) - 0.004);
  w.write_frame(f, {});
  dem::Frame planar = make_frame(1, 5, 2);
  w.write_frame(planar, {});
  ASSERT_TRUE(w.close(&err)) << err;
  dem::Frame got;
  ASSERT_TRUE(api::read_frame(path, 0, &got, &err)) << err;
  EXPECT_EQ(got.z, f.z);
  EXPECT_EQ(got.x, f.x);
  ASSERT_TRUE(api::read_frame(path, 1, &got, &err)) << err;
  EXPECT_TRUE(got.z.empty());
  H5File h(path);
  ASSERT_GE(h.id, 0);
  hid_t ds = H5Dopen2(h.id, "/frames/000000/grains/position", H5P_DEFAULT);
  ASSERT_GE(ds, 0);
  std::vector<double> xyz(15);
  H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, xyz.data());
  H5Dclose(ds);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(xyz[3 * k + 2], f.z[k]) << k;
  EXPECT_EQ(str_attr(h.id, "/frames/000000/grains/z", "units"), "m");
}

TEST_F(ResultFileTest, FrameWithoutContactsOrGridsAndDefaultsForOptionalArrays) {
  std::string path = dir_ + "/r.h5";
  api::ResultWriter w;
  std::string err;
  ASSERT_TRUE(w.open(path, &err)) << err;
  dem::Frame f = make_frame(3, 4, 0);
  f.vx.clear();
  f.id.clear();
  w.write_frame(f, {});
  ASSERT_TRUE(w.close(&err)) << err;
  dem::Frame got;
  ASSERT_TRUE(api::read_frame(path, -1, &got, &err)) << err;
  EXPECT_EQ(got.index, 3);
  EXPECT_EQ(got.vx, std::vector<double>(4, 0.0));
  EXPECT_EQ(got.id, (std::vector<uint32_t>{0, 1, 2, 3}));
  EXPECT_TRUE(got.ci.empty());
  EXPECT_EQ(api::read_job_json(path), "{}");
  api::ResultSeries s;
  ASSERT_TRUE(api::read_result_series(path, &s, &err)) << err;
  EXPECT_TRUE(s.names.empty());
  std::string xml = slurp(dir_ + "/r.xdmf");
  XmlParser parser(xml);
  auto root = parser.parse(&err);
  ASSERT_TRUE(root) << err;
  std::vector<const XmlNode*> grids;
  collect(*root, "Grid", &grids);
  EXPECT_EQ(grids.size(), 3u);  // temporal, spatial, grains (no contact grid when empty)
}

TEST_F(ResultFileTest, ReadersFailCleanlyOnBadFiles) {
  std::string err;
  api::ResultSeries s;
  EXPECT_FALSE(api::read_result_series(dir_ + "/missing.h5", &s, &err));
  EXPECT_NE(err.find("missing.h5"), std::string::npos) << err;
  std::ofstream(dir_ + "/text.h5") << "not hdf5\n";
  dem::Frame f;
  EXPECT_FALSE(api::read_frame(dir_ + "/text.h5", -1, &f, &err));
  EXPECT_NE(err.find("not an HDF5 file"), std::string::npos) << err;
  EXPECT_EQ(api::read_job_json(dir_ + "/text.h5", &err), "");
  // an HDF5 file that is not a demd result
  hid_t h = H5Fcreate((dir_ + "/other.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Fclose(h);
  EXPECT_FALSE(api::read_frame(dir_ + "/other.h5", -1, &f, &err));
  EXPECT_NE(err.find("not a demd result"), std::string::npos) << err;
}
