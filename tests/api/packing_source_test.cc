// packing_source: what a job's params.packing may name. The daemon reads its uploads, earlier
// jobs' result files and paths inside its import folder, nothing else; the CLI reads local
// paths as given.
#include "api/packing_source.h"
#include "tests/common/temp_dir.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct PackingSourceTest : ::testing::Test {
  fs::path root = demd_test::make_temp_dir("packing-source");
  fs::path import = root / "import";
  api::PackingAccess daemon;
  void SetUp() override {
    fs::create_directories(import / "sub");
    fs::create_directories(root / "uploads");
    fs::create_directories(root / "jobs");
    // a file outside the import folder whose first line a leak would show
    std::ofstream(root / "secret.txt") << "root:SECRET-HASH:19000:0:99999:7:::\n";
    std::ofstream(import / "sub" / "p.csv") << "x,y,z,r\n0.01,0.02,0,0.001\n";
    std::ofstream(import / "bad.csv") << "user:OTHER-SECRET\n1,2\n";
    daemon.local_paths = false;
    daemon.upload_dir = (root / "uploads").string();
    daemon.jobs_dir = (root / "jobs").string();
  }
  void TearDown() override { demd_test::remove_temp_dir(root); }
  std::string resolve(const std::string& ref, api::PackingSource* s = nullptr) {
    return api::resolve_packing(ref, daemon, s);
  }
};

TEST_F(PackingSourceTest, DaemonWithoutImportFolderReadsNoPath) {
  for (const std::string& ref : std::vector<std::string>{"../../../../../../etc/shadow", "/etc/passwd",
                                                        (root / "secret.txt").string(), "p.csv"}) {
    std::string err = resolve(ref);
    EXPECT_NE(err.find("reads no packing files by path"), std::string::npos) << ref << ": " << err;
    EXPECT_NE(err.find("upload:ID"), std::string::npos) << err;  // says what to do instead
    api::Packing p;
    EXPECT_FALSE(api::load_packing(ref, daemon, &p).empty());
    EXPECT_EQ(p.size(), 0u);
  }
}

TEST_F(PackingSourceTest, ImportFolderPathsStayInside) {
  daemon.import_dir = import.string();
  api::PackingSource s;
  ASSERT_EQ(resolve("sub/p.csv", &s), "");
  EXPECT_EQ(fs::path(s.path), fs::canonical(import / "sub" / "p.csv"));
  EXPECT_TRUE(s.read.regular_only);
  EXPECT_FALSE(s.read.quote_content);
  api::Packing p;
  ASSERT_EQ(api::load_packing("sub/p.csv", daemon, &p), "");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_DOUBLE_EQ(p.y[0], 0.02);

  EXPECT_NE(resolve("../secret.txt").find("\"..\""), std::string::npos);
  EXPECT_NE(resolve("sub/../../secret.txt").find("\"..\""), std::string::npos);
  EXPECT_NE(resolve((root / "secret.txt").string()).find("relative"), std::string::npos);
  EXPECT_NE(resolve("").find("relative"), std::string::npos);
  EXPECT_NE(resolve("sub/missing.csv").find("No such file"), std::string::npos)
      << resolve("sub/missing.csv");
  EXPECT_NE(resolve("sub").find("not a regular file"), std::string::npos) << resolve("sub");
  // a link inside the folder that leads out of it
  fs::create_symlink(root / "secret.txt", import / "leak.csv");
  EXPECT_NE(resolve("leak.csv").find("not a file inside"), std::string::npos) << resolve("leak.csv");
  fs::create_symlink("/dev/zero", import / "zero.csv");
  EXPECT_NE(resolve("zero.csv").find("not a file inside"), std::string::npos);
  fs::create_directory_symlink(root, import / "up");
  EXPECT_NE(resolve("up/secret.txt").find("not a file inside"), std::string::npos);
  // no message names the server's real folder
  EXPECT_EQ(resolve("sub/missing.csv").find(import.string()), std::string::npos);
}

TEST_F(PackingSourceTest, ErrorsNeverQuoteTheFileContent) {
  daemon.import_dir = import.string();
  api::Packing p;
  std::string err = api::load_packing("bad.csv", daemon, &p);
  ASSERT_FALSE(err.empty());
  EXPECT_EQ(err.find("OTHER-SECRET"), std::string::npos) << err;
  EXPECT_EQ(err.find("user:"), std::string::npos) << err;
  EXPECT_NE(err.find("bad.csv"), std::string::npos) << err;  // names the reference
  EXPECT_EQ(err.find(import.string()), std::string::npos) << err;  // not where it lies
  // the CLI, reading its user's own file, quotes it
  api::PackingAccess cli;
  err = api::load_packing((import / "bad.csv").string(), cli, &p);
  EXPECT_NE(err.find("user:OTHER-SECRET"), std::string::npos) << err;
}

TEST_F(PackingSourceTest, FifoAndOversizedFilesInTheFolderAreRefused) {
  daemon.import_dir = import.string();
  ASSERT_EQ(mkfifo((import / "fifo.csv").c_str(), 0600), 0);
  auto f = std::async(std::launch::async, [&] {
    api::Packing p;
    return api::load_packing("fifo.csv", daemon, &p);
  });
  ASSERT_EQ(f.wait_for(std::chrono::seconds(5)), std::future_status::ready) << "blocked on a FIFO";
  EXPECT_NE(f.get().find("not a regular file"), std::string::npos);
  EXPECT_NE(resolve("fifo.csv").find("not a regular file"), std::string::npos);

  daemon.max_bytes = 10;
  EXPECT_NE(resolve("sub/p.csv").find("more than the 10 bytes"), std::string::npos)
      << resolve("sub/p.csv");
  api::Packing p;
  EXPECT_NE(api::load_packing("sub/p.csv", daemon, &p).find("more than the 10 bytes"),
            std::string::npos);
}

TEST_F(PackingSourceTest, UploadsAndJobsByReference) {
  const std::string id = "0123456789abcdef";
  EXPECT_NE(resolve("upload:" + id).find("no such upload"), std::string::npos);
  EXPECT_NE(resolve("upload:../../secret").find("16 hex digits"), std::string::npos);
  EXPECT_NE(resolve("upload:0123456789ABCDEF").find("16 hex digits"), std::string::npos);
  std::ofstream(root / "uploads" / (id + ".csv")) << "x,y,z,r\n0,0,0,0.002\n";
  api::PackingSource s;
  ASSERT_EQ(resolve("upload:" + id, &s), "");
  EXPECT_FALSE(s.result_file);
  api::Packing p;
  ASSERT_EQ(api::load_packing("upload:" + id, daemon, &p), "");
  EXPECT_DOUBLE_EQ(p.r[0], 0.002);

  EXPECT_NE(resolve("job:abc").find("no result file"), std::string::npos);
  EXPECT_NE(resolve("job:../x").find("not a job id"), std::string::npos);
  fs::create_directories(root / "jobs" / "abc");
  std::ofstream(root / "jobs" / "abc" / "result.h5") << "stand-in";
  ASSERT_EQ(resolve("job:abc", &s), "");
  EXPECT_TRUE(s.result_file);
  EXPECT_EQ(s.frame, -2);  // the settled packing, the result file's first frame

  // the CLI has no daemon folders: it says so rather than guessing
  api::PackingAccess cli;
  EXPECT_NE(api::resolve_packing("upload:" + id, cli, nullptr).find("daemon"), std::string::npos);
  EXPECT_NE(api::resolve_packing("job:abc", cli, nullptr).find("daemon"), std::string::npos);
}

TEST(PackingSourceCli, LocalPathsAsGiven) {
  api::PackingAccess cli;
  api::PackingSource s;
  ASSERT_EQ(api::resolve_packing("/some/where/run.h5", cli, &s, false), "");
  EXPECT_EQ(s.path, "/some/where/run.h5");
  EXPECT_TRUE(s.result_file);
  EXPECT_EQ(s.frame, -1);  // a result file given by path: the body where that run ended
  EXPECT_FALSE(s.read.regular_only);
}

}  // namespace
