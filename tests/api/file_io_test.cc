// file_io: atomic writes, and the bounded read of a file a request names (no FIFO stall, no
// device, no final link, a size cap, and no content in the messages).
#include "api/file_io.h"
#include "tests/common/temp_dir.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>

namespace {

namespace fs = std::filesystem;

struct FileIo : ::testing::Test {
  fs::path dir = demd_test::make_temp_dir("file-io");
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { demd_test::remove_temp_dir(dir); }
  std::string put(const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
    return (dir / name).string();
  }
};

TEST_F(FileIo, AtomicWriteReplacesAndLeavesNoTemporary) {
  const std::string p = (dir / "a.txt").string();
  ASSERT_TRUE(api::write_atomic(p, "one"));
  ASSERT_TRUE(api::write_atomic(p, "two", false));
  std::string got;
  ASSERT_TRUE(api::read_file(p, &got));
  EXPECT_EQ(got, "two");
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  EXPECT_FALSE(api::write_atomic((dir / "no" / "such" / "dir.txt").string(), "x"));
  EXPECT_FALSE(api::read_file((dir / "missing").string(), &got));
}

TEST_F(FileIo, RegularFileReadWithinTheCap) {
  const std::string p = put("p.csv", "x,y,z,r\n0,0,0,1\n");
  std::string got, err;
  ASSERT_TRUE(api::read_regular_file(p, 100, &got, &err)) << err;
  EXPECT_EQ(got, "x,y,z,r\n0,0,0,1\n");
  EXPECT_FALSE(api::read_regular_file(p, 10, &got, &err));
  EXPECT_NE(err.find("more than the 10 bytes"), std::string::npos) << err;
  EXPECT_TRUE(api::check_regular_file(p, 100, &err));
  EXPECT_FALSE(api::check_regular_file(p, 10, &err));
}

// A FIFO with no writer would block an ifstream forever (a worker stuck, the daemon unable to
// stop); the bounded read returns at once and refuses it.
TEST_F(FileIo, FifoIsRefusedWithoutBlocking) {
  const std::string p = (dir / "fifo").string();
  ASSERT_EQ(mkfifo(p.c_str(), 0600), 0);
  auto f = std::async(std::launch::async, [&] {
    std::string got, err;
    bool ok = api::read_regular_file(p, 1 << 20, &got, &err);
    return std::make_pair(ok, err);
  });
  ASSERT_EQ(f.wait_for(std::chrono::seconds(5)), std::future_status::ready)
      << "read_regular_file blocked on a FIFO";
  auto [ok, err] = f.get();
  EXPECT_FALSE(ok);
  EXPECT_NE(err.find("not a regular file"), std::string::npos) << err;
  EXPECT_FALSE(api::check_regular_file(p, 1 << 20, &err));
}

TEST_F(FileIo, DevicesFoldersAndLinksAreRefused) {
  std::string got, err;
  EXPECT_FALSE(api::read_regular_file("/dev/zero", 1 << 20, &got, &err));
  EXPECT_NE(err.find("not a regular file"), std::string::npos) << err;
  EXPECT_TRUE(got.empty());
  EXPECT_FALSE(api::read_regular_file(dir.string(), 1 << 20, &got, &err));
  const std::string target = put("target.csv", "x,y,z,r\n");
  fs::create_symlink(target, dir / "link.csv");
  EXPECT_FALSE(api::read_regular_file((dir / "link.csv").string(), 1 << 20, &got, &err));
  EXPECT_NE(err.find("symbolic link"), std::string::npos) << err;
}

TEST(FileIoHash, Fnv1aIsStableAndSpreads) {
  // the FNV-1a 64 offset basis for no bytes, and the published value for "a"
  EXPECT_EQ(api::fnv1a_hex(""), "cbf29ce484222325");
  EXPECT_EQ(api::fnv1a_hex("a"), "af63dc4c8601ec8c");
  EXPECT_NE(api::fnv1a_hex("x,y,z,r\n"), api::fnv1a_hex("x,y,z,r\n\n"));
}

}  // namespace
