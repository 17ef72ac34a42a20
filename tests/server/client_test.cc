// The command-line client (server/client.cc) against an in-process daemon: a job's name and tags
// from `dem submit --name --tag`, and `dem list --tag/--search` with its NAME and TAGS columns.
#include <gtest/gtest.h>

#include <fstream>

#include "server/client.h"
#include "tests/server/test_daemon.h"

using namespace testing_server;
using nlohmann::json;

TEST(DemClient, SubmitSetsANameAndTagsAndListFiltersThem) {
  FakeRunner fake;
  fake.duration_ms = 1;
  TestDaemon t(fake.fn());
  const fs::path file = t.dir / "job.json";
  json j = tiny_job();
  j["tags"] = json::array({"from-file"});
  std::ofstream(file) << j.dump();
  const std::string url = t.d->base_url();
  testing::internal::CaptureStdout();
  int rc = server::run_client_command("submit", {file.string(), "--name", "loose sand A", "--tag", "sweep",
                                                 "--tag", "d50:5mm", "--server", url});
  std::string out = testing::internal::GetCapturedStdout();
  ASSERT_EQ(rc, 0) << out;
  const std::string id = out.substr(0, out.find('\n'));
  json rec = t.get_job(id);
  ASSERT_TRUE(rec.is_object()) << id;
  EXPECT_EQ(rec["name"], "loose sand A");
  EXPECT_EQ(rec["tags"], json::array({"from-file", "sweep", "d50:5mm"}));  // the file's, then the options'
  const std::string other = t.submit();
  // a bad tag: the daemon's 422, a non-zero exit
  EXPECT_NE(server::run_client_command("submit", {file.string(), "--tag", "no spaces", "--server", url}), 0);

  auto list = [&](std::vector<std::string> args) {
    args.push_back("--server");
    args.push_back(url);
    testing::internal::CaptureStdout();
    EXPECT_EQ(server::run_client_command("list", args), 0);
    return testing::internal::GetCapturedStdout();
  };
  std::string l = list({"--tag", "d50:5mm"});
  EXPECT_NE(l.find("NAME"), std::string::npos) << l;
  EXPECT_NE(l.find(id), std::string::npos) << l;
  EXPECT_NE(l.find("loose sand A"), std::string::npos) << l;
  EXPECT_NE(l.find("from-file,sweep,d50:5mm"), std::string::npos) << l;
  EXPECT_EQ(l.find(other), std::string::npos) << l;
  l = list({"--search", "LOOSE SAND"});
  EXPECT_NE(l.find(id), std::string::npos) << l;
  EXPECT_EQ(l.find(other), std::string::npos) << l;
  l = list({});
  EXPECT_NE(l.find(other), std::string::npos) << l;
}
