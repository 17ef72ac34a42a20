// packing_io_test.cc: CSV packing reader (good and bad files; every error names the line),
// writer round trip, and packings taken from a result file.
#include "api/packing_io.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "api/result_file.h"
#include "tests/common/temp_dir.h"

namespace {

class PackingIoTest : public demd_test::TempDirTest {
 protected:
  std::string file(const std::string& name, const std::string& content) {
    std::string p = dir_ + "/" + name;
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  std::string dir_;
};

}  // namespace

TEST_F(PackingIoTest, ReadsGoodFiles) {
  api::Packing p;
  std::string err;
  ASSERT_TRUE(api::read_packing_csv(file("a.csv", "x,y,z,r\n0,0,0,0.001\n0.002,0,0,0.001\n"), &p,
                                    &err))
      << err;
  EXPECT_EQ(p.size(), 2u);
  EXPECT_EQ(p.x[1], 0.002);
  EXPECT_EQ(p.r[0], 0.001);

  // any column order, whitespace, CRLF, BOM, comments, blank lines, exponents, signs
  std::string text =
      "\xEF\xBB\xBF# packing from somewhere\r\n"
      "  r ,\tx, z ,y \r\n"
      "\r\n"
      " 1e-3 , -2.5e-3 , 0 , +4E-3\r\n"
      "# a comment between grains\n"
      "0.0015,1,2,3";  // no final newline
  ASSERT_TRUE(api::read_packing_csv(file("b.csv", text), &p, &err)) << err;
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.r[0], 1e-3);
  EXPECT_EQ(p.x[0], -2.5e-3);
  EXPECT_EQ(p.z[0], 0.0);
  EXPECT_EQ(p.y[0], 4e-3);
  EXPECT_EQ(p.r[1], 0.0015);
  EXPECT_EQ(p.x[1], 1.0);
  EXPECT_EQ(p.z[1], 2.0);
  EXPECT_EQ(p.y[1], 3.0);
}

TEST_F(PackingIoTest, BadFilesNameTheLineAndTheProblem) {
  struct Case {
    const char* content;
    const char* line;  // expected ":N:" in the message
    const char* what;  // expected substring
  };
  const std::vector<Case> cases = {
      {"", ":1:", "empty file"},
      {"\n\n# only comments\n", ":1:", "empty file"},
      {"x,y,z,r\n", ":1:", "no grains"},
      {"0,0,0,0.001\n", ":1:", "no header"},
      {"x,y,r\n0,0,0.001\n", ":1:", "missing column \"z\""},
      {"x,y,z,r,q\n", ":1:", "unknown column \"q\""},
      {"x,y,z,x\n", ":1:", "duplicate column \"x\""},
      {"x,y,,z,r\n", ":1:", "empty column name"},
      {"x,y,z,r\n0,0,0,0.001\n1,a,0,0.001\n", ":3:", "column y: \"a\" is not a number"},
      {"x,y,z,r\n0,0,0,0.001\n1,0.5x,0,0.001\n", ":3:", "is not a number"},
      {"x,y,z,r\n0,0,0,0.001\n\n1,0,0\n", ":4:", "3 fields, expected 4"},
      {"x,y,z,r\n0,0,0,0.001,\n", ":2:", "5 fields, expected 4"},
      {"x,y,z,r\n0,0,0,-0.001\n", ":2:", "must be positive"},
      {"x,y,z,r\n0,0,0,0\n", ":2:", "must be positive"},
      {"x,y,z,r\nnan,0,0,0.001\n", ":2:", "not finite"},
      {"x,y,z,r\n0,inf,0,0.001\n", ":2:", "not finite"},
      {"x,y,z,r\n0,0,-INF,0.001\n", ":2:", "not finite"},
      {"x,y,z,r\n0,0,0,1e999\n", ":2:", "out of range"},
      {"x,y,z,r\n0,0,0,0.001\nx,y,z,r\n1,1,1,0.001\n", ":3:", "duplicate header"},
      {"x,y,z,r\n0, ,0,0.001\n", ":2:", "column y: empty value"},
      {"x,y,z,r\n0,0,0,\n", ":2:", "column r: empty value"},
      {"x,y,z,r\n--1,0,0,0.001\n", ":2:", "not a number"},
      {"x,y,z,r\n+,0,0,0.001\n", ":2:", "not a number"},
      {"x,y,z,r\n0 1,0,0,0.001\n", ":2:", "not a number"},
  };
  int k = 0;
  for (const Case& c : cases) {
    std::string path = file("bad" + std::to_string(k++) + ".csv", c.content);
    api::Packing p;
    p.x = {42};  // untouched on failure
    std::string err;
    EXPECT_FALSE(api::read_packing_csv(path, &p, &err)) << c.content;
    EXPECT_NE(err.find(path + c.line), std::string::npos) << "got: " << err;
    EXPECT_NE(err.find(c.what), std::string::npos) << "got: " << err;
    EXPECT_EQ(p.x, std::vector<double>{42});
  }
  api::Packing p;
  std::string err;
  EXPECT_FALSE(api::read_packing_csv(dir_ + "/missing.csv", &p, &err));
  EXPECT_NE(err.find("missing.csv: cannot open"), std::string::npos) << err;
  EXPECT_FALSE(api::read_packing_csv(file("nul.csv", std::string("x,y,z,r\n0,0\0,0,1\n", 17)),
                                     &p, &err));
  EXPECT_NE(err.find("not a text file"), std::string::npos) << err;
  EXPECT_FALSE(api::read_packing_csv(dir_, &p, nullptr));  // a directory; null err is fine
}

TEST_F(PackingIoTest, WriteReadRoundTripIsExactAndAtomic) {
  api::Packing p;
  for (int k = 0; k < 50; ++k) {
    p.x.push_back(0.1 / 3 * k);
    p.y.push_back(-1e-7 * k * k);
    p.z.push_back(0);
    p.r.push_back(0.001 + 1e-6 / 7 * k);
  }
  std::string path = dir_ + "/p.csv", err;
  ASSERT_TRUE(api::write_packing_csv(path, p, &err)) << err;
  EXPECT_NE(access((path + ".tmp").c_str(), F_OK), 0);
  api::Packing q;
  ASSERT_TRUE(api::read_packing_csv(path, &q, &err)) << err;
  EXPECT_EQ(q.x, p.x);
  EXPECT_EQ(q.y, p.y);
  EXPECT_EQ(q.z, p.z);
  EXPECT_EQ(q.r, p.r);

  api::Packing bad = p;
  bad.r[3] = 0;
  EXPECT_FALSE(api::write_packing_csv(dir_ + "/bad.csv", bad, &err));
  EXPECT_NE(err.find("grain 3"), std::string::npos) << err;
  bad = p;
  bad.z.pop_back();
  EXPECT_FALSE(api::write_packing_csv(dir_ + "/bad.csv", bad, &err));
  EXPECT_NE(access((dir_ + "/bad.csv").c_str(), F_OK), 0);
  EXPECT_FALSE(api::write_packing_csv(dir_ + "/no/dir/p.csv", p, &err));
}

TEST_F(PackingIoTest, ReadsFirstAndLastFrameOfAResultFile) {
  std::string path = dir_ + "/result.h5", err;
  {
    api::ResultWriter w;
    ASSERT_TRUE(w.open(path, &err)) << err;
    for (int fi = 0; fi < 3; ++fi) {
      dem::Frame f;
      f.index = fi;
      for (int k = 0; k < 4 + fi; ++k) {
        f.x.push_back(k + 0.5 * fi);
        f.y.push_back(-k);
        f.r.push_back(0.25 + 0.01 * k);
      }
      w.write_frame(f, {});
    }
    ASSERT_TRUE(w.close(&err)) << err;
  }
  api::Packing p;
  ASSERT_TRUE(api::read_packing_h5(path, &p, &err)) << err;
  ASSERT_EQ(p.size(), 6u);
  EXPECT_EQ(p.x[1], 2.0);
  EXPECT_EQ(p.z, std::vector<double>(6, 0.0));
  EXPECT_EQ(p.r[5], 0.30);
  ASSERT_TRUE(api::read_packing_h5(path, &p, &err, -2)) << err;
  EXPECT_EQ(p.size(), 4u);
  EXPECT_EQ(p.x[1], 1.0);
  ASSERT_TRUE(api::read_packing_h5(path, &p, &err, 1)) << err;
  EXPECT_EQ(p.size(), 5u);
  EXPECT_FALSE(api::read_packing_h5(path, &p, &err, 9));
  EXPECT_FALSE(api::read_packing_h5(dir_ + "/none.h5", &p, &err));
  EXPECT_NE(err.find("none.h5"), std::string::npos) << err;
  // read_packing takes the path's kind from its name: the result file's given frame, or a CSV
  EXPECT_TRUE(api::is_result_file(path));
  EXPECT_FALSE(api::is_result_file(dir_ + "/p.csv"));
  ASSERT_TRUE(api::read_packing(path, &p, &err, -2)) << err;
  EXPECT_EQ(p.size(), 4u);
  const std::string csv = file("p.csv", "x,y,z,r\n1,2,3,0.5\n");
  ASSERT_TRUE(api::read_packing(csv, &p, &err, -2)) << err;
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p.z[0], 3.0);
}
