// Packings a job may start from, through a real daemon: uploads (POST /api/v1/packings), an
// earlier job's settled packing ("job:ID"), the operator's import folder (--packing-dir), and
// no other file on the server, whatever path a job names.
#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <vector>

#include "api/file_io.h"
#include "api/packing_io.h"
#include "server/client.h"
#include "server/packing_store.h"
#include "tests/server/test_daemon.h"

using namespace testing_server;
using nlohmann::json;

namespace {

const char* kCsv = "x,y,z,r\n0.01,0.02,0,0.001\n0.013,0.02,0,0.0012\n";

json earth_pressure_job() {
  return {{"scene", "earth_pressure"},
          {"params", {{"d50", 0.01}, {"count", 150}, {"length", 0.15}, {"height", 0.1},
                      {"wall_velocity", 0.2}, {"u_over_h_end", 0.01}, {"settle_max_time", 1.0}}},
          {"output", {{"frames_at", {0.01}}, {"frame_every", 0.0}}}};
}

json with_packing(json job, const std::string& ref) {
  job["params"]["packing"] = ref;
  return job;
}

httplib::Result post_job(TestDaemon& t, const json& job) {
  return t.cli->Post("/api/v1/jobs", job.dump(), "application/json");
}

std::string first_message(const json& p) {
  return p.is_object() && p["errors"].is_array() && !p["errors"].empty()
             ? p["errors"][0].value("pointer", "") + " " + p["errors"][0].value("message", "")
             : "";
}

}  // namespace

TEST(PackingStore, SameBytesOneUploadAndBadFilesRefused) {
  fs::path dir = make_temp_dir("packings");
  server::PackingStore st((dir / "p").string(), 1000, 3);
  auto a = st.save(kCsv);
  ASSERT_EQ(a.status, 201) << a.error;
  EXPECT_EQ(a.info["grains"], 2);
  const std::string id = a.info["id"];
  EXPECT_EQ(id.rfind("upload:", 0), 0u);
  auto b = st.save(kCsv);
  EXPECT_EQ(b.status, 200);
  EXPECT_EQ(b.info["id"], id);
  EXPECT_EQ(st.list().size(), 1u);
  auto bad = st.save("x,y,z,r\n0,abc,0,1\n");
  EXPECT_EQ(bad.status, 422);
  EXPECT_NE(bad.error.find(":2:"), std::string::npos) << bad.error;  // the line
  EXPECT_EQ(st.save(std::string(1001, 'x')).status, 413);
  EXPECT_EQ(st.save("x,y,z,r\n1,0,0,1\n2,0,0,1\n3,0,0,1\n4,0,0,1\n").status, 422);  // > 3 grains
  EXPECT_TRUE(st.remove(id.substr(7)));
  EXPECT_FALSE(st.info(id.substr(7)));
  EXPECT_FALSE(st.remove("../../etc/passwd"));
  fs::remove_all(dir);
}

// Every path the hostile-client review tried is refused at submission, with the pointer and a
// message that quotes nothing of the file, and the daemon goes on serving.
TEST(PackingRoutes, NoFileOutsideWhatAJobMayRead) {
  FakeRunner fake;
  TestDaemon t(fake.fn());
  const std::string fifo = (t.dir / "fifo").string();
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& ref : std::vector<std::string>{
           "../../../../../../etc/shadow", "/etc/passwd", "/dev/zero", fifo,
           (t.dir / "secret.txt").string(), "secret.txt", "upload:0123456789abcdef",
           "job:nosuchjob"}) {
    auto t0 = std::chrono::steady_clock::now();
    json p = expect_problem(post_job(t, with_packing(earth_pressure_job(), ref)), 422);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5)) << ref;
    const std::string m = first_message(p);
    EXPECT_EQ(m.rfind("/params/packing ", 0), 0u) << ref << ": " << p.dump();
    EXPECT_EQ(m.find("root:"), std::string::npos) << m;
    EXPECT_EQ(m.find("top secret"), std::string::npos) << m;
  }
  EXPECT_TRUE(fake.started().empty());  // no job reached a worker
  auto h = t.cli->Get("/api/v1/health");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->status, 200);
}

TEST(PackingRoutes, UploadListFetchDelete) {
  FakeRunner fake;
  TestDaemon t(fake.fn());
  // a packing is CSV: another content type (a cross-site form's text/plain) is refused
  expect_problem(t.cli->Post("/api/v1/packings", kCsv, "text/plain"), 415);
  json p = expect_problem(t.cli->Post("/api/v1/packings", "x,y,q\n1,2,3\n", "text/csv"), 422);
  EXPECT_NE(p.value("detail", "").find("unknown column \"q\""), std::string::npos) << p.dump();
  auto up = t.cli->Post("/api/v1/packings", kCsv, "text/csv; charset=utf-8");
  ASSERT_TRUE(up);
  ASSERT_EQ(up->status, 201) << up->body;
  json info = json::parse(up->body);
  const std::string id = info["id"];
  EXPECT_EQ(up->get_header_value("Location"), "/api/v1/packings/" + id.substr(7));
  EXPECT_EQ(info["bytes"], std::string(kCsv).size());
  EXPECT_EQ(info["bounds_m"]["r"], json::array({0.001, 0.0012}));
  auto again = t.cli->Post("/api/v1/packings", kCsv, "text/csv");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 200);
  auto list = t.cli->Get("/api/v1/packings");
  ASSERT_TRUE(list);
  EXPECT_EQ(json::parse(list->body)["packings"].size(), 1u);
  auto one = t.cli->Get(("/api/v1/packings/" + id).c_str());  // the "upload:" form works too
  ASSERT_TRUE(one);
  EXPECT_EQ(json::parse(one->body)["grains"], 2);
  auto csv = t.cli->Get(("/api/v1/packings/" + id.substr(7) + "/csv").c_str());
  ASSERT_TRUE(csv);
  EXPECT_EQ(csv->body, kCsv);
  EXPECT_EQ(csv->get_header_value("Content-Type"), "text/csv");
  // a job names the upload
  t.submit(with_packing(earth_pressure_job(), id));
  auto del = t.cli->Delete(("/api/v1/packings/" + id.substr(7)).c_str());
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 204);
  expect_problem(t.cli->Get(("/api/v1/packings/" + id.substr(7)).c_str()), 404);
  expect_problem(post_job(t, with_packing(earth_pressure_job(), id)), 422);
}

// The operator's import folder: a relative path inside it runs; ".." and links out do not.
TEST(PackingRoutes, ImportFolderOnly) {
  FakeRunner fake;
  fs::path imp = make_temp_dir("import");
  std::ofstream(imp / "p.csv") << kCsv;
  fs::create_symlink("/etc/passwd", imp / "passwd.csv");
  TestDaemon t(fake.fn(), [&](server::DaemonOptions& o) { o.packing_dir = imp.string(); });
  t.submit(with_packing(earth_pressure_job(), "p.csv"));
  expect_problem(post_job(t, with_packing(earth_pressure_job(), "passwd.csv")), 422);
  expect_problem(post_job(t, with_packing(earth_pressure_job(), "../" + imp.filename().string() + "/p.csv")), 422);
  expect_problem(post_job(t, with_packing(earth_pressure_job(), (imp / "p.csv").string())), 422);
  fs::remove_all(imp);
}

// The real engine: a job, then a job from its settled packing, then one from an upload of the
// same grains; all three run to the end.
TEST(PackingRoutes, RealJobsFromAnEarlierJobAndFromAnUpload) {
  TestDaemon t(nullptr);
  const std::string a = t.submit(earth_pressure_job());
  json ja = t.wait_state(a, "terminal", std::chrono::seconds(120));
  ASSERT_EQ(ja["state"], "succeeded") << ja.dump();

  const std::string b = t.submit(with_packing(earth_pressure_job(), "job:" + a));
  json jb = t.wait_state(b, "terminal", std::chrono::seconds(120));
  ASSERT_EQ(jb["state"], "succeeded") << jb.dump();

  api::Packing settled;
  std::string err, csv;
  const std::string h5 = (fs::path(t.opt.data_dir) / "jobs" / a / "result.h5").string();
  ASSERT_TRUE(api::read_packing_h5(h5, &settled, &err, -2)) << err;
  ASSERT_TRUE(api::packing_csv_text(settled, &csv, &err)) << err;
  auto up = t.cli->Post("/api/v1/packings", csv, "text/csv");
  ASSERT_TRUE(up);
  ASSERT_EQ(up->status, 201) << up->body;
  EXPECT_EQ(json::parse(up->body)["grains"], settled.size());
  const std::string c = t.submit(with_packing(earth_pressure_job(), json::parse(up->body)["id"]));
  json jc = t.wait_state(c, "terminal", std::chrono::seconds(120));
  ASSERT_EQ(jc["state"], "succeeded") << jc.dump();
}

// `dem submit` of a job whose params.packing is a file on the client's machine uploads it and
// submits the job with the upload's id (the daemon itself would refuse the path).
TEST(PackingRoutes, DemSubmitUploadsALocalPacking) {
  FakeRunner fake;
  TestDaemon t(fake.fn());
  const fs::path csv = t.dir / "mine.csv";
  std::ofstream(csv) << kCsv;
  const fs::path job = t.dir / "job.json";
  std::ofstream(job) << with_packing(earth_pressure_job(), csv.string()).dump();
  testing::internal::CaptureStdout();
  int rc = server::run_client_command("submit", {job.string(), "--server", t.d->base_url()});
  const std::string id = testing::internal::GetCapturedStdout();
  ASSERT_EQ(rc, 0);
  auto rec = t.get_job(id.substr(0, id.find('\n')));
  ASSERT_TRUE(rec.is_object()) << id;
  const std::string ref = rec["job"]["params"]["packing"];
  EXPECT_EQ(ref, "upload:" + api::fnv1a_hex(kCsv));
  auto list = t.cli->Get("/api/v1/packings");
  EXPECT_EQ(json::parse(list->body)["packings"].size(), 1u);
  // a path that is no local file goes to the daemon as it is, and the daemon refuses it
  std::ofstream(job) << with_packing(earth_pressure_job(), "no/such/file.csv").dump();
  EXPECT_NE(server::run_client_command("submit", {job.string(), "--server", t.d->base_url()}), 0);
}
