#include "server/client.h"

#include <httplib.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "api/file_io.h"
#include "api/packing_io.h"

namespace server {

using nlohmann::json;
namespace fs = std::filesystem;

void SseParser::feed(const char* data, size_t n) {
  buf_.append(data, n);
  size_t start = 0;
  for (;;) {
    size_t nl = buf_.find('\n', start);
    if (nl == std::string::npos) break;
    std::string l = buf_.substr(start, nl - start);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    line(l);
    start = nl + 1;
  }
  buf_.erase(0, start);
}

void SseParser::line(const std::string& l) {
  if (l.empty()) {  // dispatch
    if (has_data_) {
      if (cur_.event.empty()) cur_.event = "message";
      if (!cur_.id.empty()) last_id_ = cur_.id;
      on_event_(cur_);
    }
    cur_ = Message{};
    has_data_ = false;
    return;
  }
  if (l[0] == ':') return;  // comment (keep-alive)
  auto colon = l.find(':');
  std::string field = l.substr(0, colon);
  std::string value = colon == std::string::npos ? "" : l.substr(colon + 1);
  if (!value.empty() && value[0] == ' ') value.erase(0, 1);
  if (field == "id") {
    cur_.id = value;
  } else if (field == "event") {
    cur_.event = value;
  } else if (field == "data") {
    if (has_data_) cur_.data += "\n";
    cur_.data += value;
    has_data_ = true;
  }
}

std::string client_usage() {
  return "  dem submit JOB.json [--priority P] [--idempotency-key K] [--name N] [--tag T]...\n"
         "                           prints the job id (--name and --tag set the job's name\n"
         "                           and add to its tags)\n"
         "                           (a params.packing file on this machine is uploaded first)\n"
         "  dem status ID            the job as JSON\n"
         "  dem watch ID             progress on stderr, the summary JSON on stdout at the end\n"
         "  dem cancel ID\n"
         "  dem fetch ID --out DIR   result.h5, result.xdmf and series.json into DIR\n"
         "  dem list [--state S] [--tag T] [--search TEXT] [--limit N]\n"
         "  dem study submit STUDY.json   prints the study id (a study: docs/api.md, \"Studies\")\n"
         "  dem study watch ID [--interval S]  one line per change of the members' states,\n"
         "                           until every member has ended (exit 0: all succeeded)\n"
         "  dem study fetch ID [--out DIR]  table.csv, table.h5 and study.json (with the\n"
         "                           aggregates) into DIR (default .)\n"
         "  every one takes --server URL (default $DEMD_URL or http://127.0.0.1:8080);\n"
         "  $DEMD_TOKEN is sent as the bearer token\n";
}

bool is_client_command(const std::string& cmd) {
  return cmd == "submit" || cmd == "status" || cmd == "watch" || cmd == "cancel" ||
         cmd == "fetch" || cmd == "list" || cmd == "study";
}

namespace {

struct Conn {
  ClientOptions opt;
  std::unique_ptr<httplib::Client> cli;
  explicit Conn(ClientOptions o) : opt(std::move(o)) {
    cli = std::make_unique<httplib::Client>(opt.url);
    cli->set_connection_timeout(5, 0);
    cli->set_read_timeout(60, 0);
    if (!opt.token.empty()) cli->set_bearer_token_auth(opt.token);
  }
};

// Prints why a request failed; returns the exit status to use.
int report(const httplib::Result& res, const std::string& what, const ClientOptions& opt) {
  if (!res) {
    std::fprintf(stderr, "dem: cannot reach demd at %s (%s): %s\n", opt.url.c_str(),
                 httplib::to_string(res.error()).c_str(), what.c_str());
    return 3;
  }
  json p = json::parse(res->body, nullptr, false);
  if (p.is_object() && p.contains("title")) {
    std::fprintf(stderr, "dem: %s: %d %s: %s\n", what.c_str(), res->status,
                 p.value("title", "").c_str(), p.value("detail", "").c_str());
    if (p.contains("errors") && p["errors"].is_array()) {
      for (const auto& e : p["errors"]) {
        std::string where = e.value("pointer", e.value("parameter", ""));
        // a study's problem names its member first
        if (e.contains("where") && e["where"].is_string()) where = e["where"].get<std::string>() + " " + where;
        std::fprintf(stderr, "  %s: %s\n", where.c_str(), e.value("message", "").c_str());
      }
    }
  } else {
    std::fprintf(stderr, "dem: %s: HTTP %d\n", what.c_str(), res->status);
  }
  return 1;
}

// The query-string form of s: unreserved characters as they are, every other byte as %XX.
std::string url_encode(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

bool take_option(std::vector<std::string>& args, const std::string& name, std::string* value) {
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == name && i + 1 < args.size()) {
      *value = args[i + 1];
      args.erase(args.begin() + static_cast<long>(i), args.begin() + static_cast<long>(i) + 2);
      return true;
    }
    if (args[i].rfind(name + "=", 0) == 0) {
      *value = args[i].substr(name.size() + 1);
      args.erase(args.begin() + static_cast<long>(i));
      return true;
    }
  }
  return false;
}

bool g_bar_drawn = false;  // a progress bar is on the current stderr line

void progress_bar(const json& p) {
  g_bar_drawn = true;
  // the job's overall fraction (every phase), as the console shows it; the phase's own as a
  // fallback for an event without it
  double frac = p.value("overall", p.value("progress", 0.0));
  if (frac < 0) frac = 0;
  if (frac > 1) frac = 1;
  const int width = 30;
  int fill = static_cast<int>(frac * width + 0.5);
  std::string bar(static_cast<size_t>(fill), '#');
  bar.resize(width, ' ');
  std::string eta = "";
  if (p.contains("eta_s") && p["eta_s"].is_number() && p["eta_s"].get<double>() >= 0) {
    char b[32];
    std::snprintf(b, sizeof b, " eta %.0fs", p["eta_s"].get<double>());
    eta = b;
  }
  std::fprintf(stderr, "\r[%s] %5.1f%% %-6s step %lld u/h %.4f%s   ", bar.c_str(), frac * 100,
               p.value("phase", "").c_str(), p.value("step", 0LL), p.value("u_over_h", 0.0),
               eta.c_str());
  std::fflush(stderr);
}

bool is_terminal_state(const std::string& s) {
  return s == "succeeded" || s == "failed" || s == "cancelled";
}

int cmd_watch(Conn& c, const std::string& id) {
  std::string last_id;
  bool ended = false;
  for (int attempt = 0; attempt < 30 && !ended; ++attempt) {
    if (attempt > 0) std::this_thread::sleep_for(std::chrono::seconds(1));
    httplib::Headers h;
    if (!last_id.empty()) h.emplace("Last-Event-ID", last_id);
    SseParser parser([&](const SseParser::Message& m) {
      json d = json::parse(m.data, nullptr, false);
      if (m.event == "progress" && d.is_object()) progress_bar(d);
      if (m.event == "state" && d.is_object()) {
        std::string st = d.value("state", "");
        if (is_terminal_state(st)) ended = true;
        std::fprintf(stderr, "%s%s %s\n", g_bar_drawn ? "\n" : "", id.c_str(), st.c_str());
        g_bar_drawn = false;
      }
    });
    int status = 0;
    auto res = c.cli->Get(
        "/api/v1/jobs/" + id + "/events", h,
        [&](const httplib::Response& r) {
          status = r.status;
          return r.status == 200;
        },
        [&](const char* data, size_t n) {
          parser.feed(data, n);
          return true;
        });
    if (!parser.last_id().empty()) last_id = parser.last_id();
    if (res && status != 200) return report(res, "watch " + id, c.opt);
    if (!res && attempt == 0 && last_id.empty()) return report(res, "watch " + id, c.opt);
    if (res && !ended) ended = true;  // the server closed the stream: the job has ended
  }
  auto res = c.cli->Get("/api/v1/jobs/" + id);
  if (!res || res->status != 200) return report(res, "status " + id, c.opt);
  json j = json::parse(res->body, nullptr, false);
  std::string st = j.value("state", "");
  if (st == "succeeded") {
    std::cout << j["summary"].dump(2) << std::endl;
    return 0;
  }
  std::cout << j.dump(2) << std::endl;
  if (j.contains("error") && j["error"].is_string()) {
    std::fprintf(stderr, "dem: job %s %s: %s\n", id.c_str(), st.c_str(),
                 j["error"].get<std::string>().c_str());
  }
  return 1;
}

int download(Conn& c, const std::string& path, const fs::path& dest) {
  fs::path tmp = dest;
  tmp += ".part";
  std::ofstream out(tmp, std::ios::binary);
  if (!out) {
    std::fprintf(stderr, "dem: cannot write %s\n", tmp.string().c_str());
    return 1;
  }
  int status = 0;
  std::string err_body;
  auto res = c.cli->Get(
      path, httplib::Headers{},
      [&](const httplib::Response& r) {
        status = r.status;
        return true;
      },
      [&](const char* data, size_t n) {
        if (status == 200) {
          out.write(data, static_cast<std::streamsize>(n));
        } else {
          err_body.append(data, n);
        }
        return true;
      });
  out.close();
  if (!res || status != 200) {
    fs::remove(tmp);
    if (res) res.value().body = err_body;
    return report(res, "fetch " + path, c.opt);
  }
  fs::rename(tmp, dest);
  std::fprintf(stderr, "%s\n", dest.string().c_str());
  return 0;
}

// When `ref` is a file on this machine (not "upload:ID" or "job:ID"), uploads it as a packing
// (a result file's last frame as CSV) and sets *id to its upload reference; 0, or the exit
// status of a failure. A ref that is no local file is left to the daemon (a path inside its
// --packing-dir).
int upload_local_packing(Conn& c, const std::string& ref, std::string* id) {
  id->clear();
  std::error_code ec;
  if (ref.empty() || ref.rfind("upload:", 0) == 0 || ref.rfind("job:", 0) == 0 ||
      !fs::is_regular_file(ref, ec))
    return 0;
  std::string csv, err;
  if (api::is_result_file(ref)) {
    api::Packing p;
    if (!api::read_packing(ref, &p, &err, -1) || !api::packing_csv_text(p, &csv, &err)) {
      std::fprintf(stderr, "dem: params.packing: %s\n", err.c_str());
      return 2;
    }
  } else if (!api::read_file(ref, &csv)) {
    std::fprintf(stderr, "dem: cannot read the packing %s\n", ref.c_str());
    return 2;
  }
  auto res = c.cli->Post("/api/v1/packings", csv, "text/csv");
  if (!res || (res->status != 201 && res->status != 200))
    return report(res, "upload of the packing " + ref, c.opt);
  json info = json::parse(res->body, nullptr, false);
  *id = info.value("id", "");
  std::fprintf(stderr, "dem: packing %s uploaded as %s (%lld grains)\n", ref.c_str(), id->c_str(),
               info.value("grains", 0LL));
  return 0;
}

// The body of a JSON file; false (with a message) when it cannot be read.
bool read_json_file(const std::string& path, json* out) {
  std::string text;
  if (!api::read_file(path, &text)) {
    std::fprintf(stderr, "dem: cannot read %s\n", path.c_str());
    return false;
  }
  *out = json::parse(text, nullptr, false);
  if (out->is_discarded()) {
    std::fprintf(stderr, "dem: %s is not valid JSON\n", path.c_str());
    return false;
  }
  return true;
}

// A job's params.packing that names a file of this machine goes up first (the daemon reads no
// path a client names, api/packing_source.h); the job then names the upload. 0 or the exit status.
int upload_job_packing(Conn& c, json& job) {
  // looked up without operator[], which would add a null "packing" to the job
  const auto params = job.is_object() ? job.find("params") : job.end();
  if (!job.is_object() || params == job.end() || !params->is_object() || !params->contains("packing") ||
      !(*params)["packing"].is_string())
    return 0;
  std::string id;
  int rc = upload_local_packing(c, job["params"]["packing"].get<std::string>(), &id);
  if (rc == 0 && !id.empty()) job["params"]["packing"] = id;
  return rc;
}

std::string counts_line(const json& s) {
  const json& n = s["counts"];
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s %s: %lld queued, %lld running, %lld succeeded, %lld failed, %lld cancelled (of %lld)",
                s.value("id", "").c_str(), s.value("state", "").c_str(), n.value("queued", 0LL),
                n.value("running", 0LL), n.value("succeeded", 0LL), n.value("failed", 0LL),
                n.value("cancelled", 0LL), n.value("total", 0LL));
  return buf;
}

int cmd_study(Conn& c, std::vector<std::string> args) {
  const std::string usage = "usage: dem study submit STUDY.json | watch ID [--interval S] | fetch ID [--out DIR]\n";
  if (args.size() < 2) {
    std::fprintf(stderr, "%s", usage.c_str());
    return 2;
  }
  const std::string sub = args[0];
  args.erase(args.begin());
  if (sub == "submit") {
    json body;
    if (!read_json_file(args[0], &body)) return 2;
    if (body.is_object() && body.contains("base")) {
      if (int rc = upload_job_packing(c, body["base"]); rc != 0) return rc;
    }
    auto res = c.cli->Post("/api/v1/studies", body.dump(), "application/json");
    if (!res || res->status != 201) return report(res, "study submit", c.opt);
    json s = json::parse(res->body, nullptr, false);
    std::fprintf(stderr, "dem: study %s: %lld members queued\n", s.value("id", "").c_str(),
                 s["counts"].value("total", 0LL));
    std::printf("%s\n", s.value("id", "").c_str());
    return 0;
  }
  const std::string id = args[0];
  if (sub == "watch") {
    std::string iv = "1";
    take_option(args, "--interval", &iv);
    double interval = 1;
    try {
      interval = std::max(0.05, std::stod(iv));
    } catch (...) {
      std::fprintf(stderr, "dem: --interval needs seconds\n");
      return 2;
    }
    std::string last;
    int failures = 0;
    for (;;) {
      auto res = c.cli->Get("/api/v1/studies/" + id + "?table=false");
      if (!res) {
        // the daemon restarting: try again for a while
        if (++failures > 30) return report(res, "study watch " + id, c.opt);
      } else if (res->status != 200) {
        return report(res, "study watch " + id, c.opt);
      } else {
        failures = 0;
        json s = json::parse(res->body, nullptr, false);
        const std::string line = counts_line(s);
        if (line != last) std::fprintf(stderr, "%s\n", line.c_str());
        last = line;
        const std::string st = s.value("state", "");
        if (st == "succeeded") return 0;
        if (st == "failed" || st == "cancelled") {
          for (const auto& m : s["members"]) {
            if (m["error"].is_string())
              std::fprintf(stderr, "  member %lld (%s): %s\n", m.value("index", 0LL),
                           m.value("job_id", "").c_str(), m["error"].get<std::string>().c_str());
          }
          return 1;
        }
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(interval));
    }
  }
  if (sub == "fetch") {
    std::string out = ".";
    take_option(args, "--out", &out);
    std::error_code ec;
    fs::create_directories(out, ec);
    const std::string base = "/api/v1/studies/" + id;
    int rc = download(c, base + "/table.csv", fs::path(out) / "table.csv");
    if (rc == 0) rc = download(c, base + "/table.h5", fs::path(out) / "table.h5");
    if (rc == 0) rc = download(c, base, fs::path(out) / "study.json");
    json s;
    if (rc == 0 && read_json_file((fs::path(out) / "study.json").string(), &s)) {
      const fs::path agg = fs::path(out) / "aggregates.json";
      if (!api::write_atomic(agg.string(), s["aggregates"].dump(2) + "\n")) {
        std::fprintf(stderr, "dem: cannot write %s\n", agg.string().c_str());
        return 1;
      }
      std::fprintf(stderr, "%s\n", agg.string().c_str());
    }
    return rc;
  }
  std::fprintf(stderr, "dem study: unknown subcommand %s\n%s", sub.c_str(), usage.c_str());
  return 2;
}

}  // namespace

int run_client_command(const std::string& cmd, std::vector<std::string> args) {
  ClientOptions opt;
  if (const char* u = std::getenv("DEMD_URL"); u && *u) opt.url = u;
  if (const char* t = std::getenv("DEMD_TOKEN"); t && *t) opt.token = t;
  std::string v;
  if (take_option(args, "--server", &v)) opt.url = v;
  while (!opt.url.empty() && opt.url.back() == '/') opt.url.pop_back();
  Conn c(opt);

  if (cmd == "list") {
    std::string path = "/api/v1/jobs?limit=";
    std::string limit = "50", state;
    take_option(args, "--limit", &limit);
    path += limit;
    if (take_option(args, "--state", &state)) path += "&state=" + url_encode(state);
    std::string tag, search;
    if (take_option(args, "--tag", &tag)) path += "&tag=" + url_encode(tag);
    if (take_option(args, "--search", &search)) path += "&q=" + url_encode(search);
    auto res = c.cli->Get(path);
    if (!res || res->status != 200) return report(res, "list", opt);
    json j = json::parse(res->body, nullptr, false);
    std::printf("%-16s  %-9s  %6s  %-14s  %-24s  %-20s  %s\n", "ID", "STATE", "PROG", "SCENE",
                "CREATED", "NAME", "TAGS");
    for (const auto& job : j["jobs"]) {
      std::string scene = job["scene"].is_string() ? job["scene"].get<std::string>() : "";
      std::string created = job["created_at"].is_string() ? job["created_at"].get<std::string>() : "";
      std::string name = job.contains("name") && job["name"].is_string() ? job["name"].get<std::string>() : "";
      std::string tags;
      if (job.contains("tags") && job["tags"].is_array())
        for (const auto& t : job["tags"]) if (t.is_string()) tags += (tags.empty() ? "" : ",") + t.get<std::string>();
      std::printf("%-16s  %-9s  %5.1f%%  %-14s  %-24s  %-20s  %s\n", job.value("id", "").c_str(),
                  job.value("state", "").c_str(), 100 * job.value("progress", 0.0),
                  scene.c_str(), created.c_str(), name.empty() ? "-" : name.c_str(),
                  tags.empty() ? "-" : tags.c_str());
    }
    return 0;
  }
  if (args.empty()) {
    std::fprintf(stderr, "dem %s: missing argument\n%s", cmd.c_str(), client_usage().c_str());
    return 2;
  }
  if (cmd == "study") return cmd_study(c, args);
  if (cmd == "submit") {
    std::string prio, key;
    bool has_prio = take_option(args, "--priority", &prio);
    take_option(args, "--idempotency-key", &key);
    std::string name, tag;
    const bool has_name = take_option(args, "--name", &name);
    std::vector<std::string> tags;
    while (take_option(args, "--tag", &tag)) tags.push_back(tag);
    std::ifstream f(args[0]);
    if (!f) {
      std::fprintf(stderr, "dem: cannot read %s\n", args[0].c_str());
      return 2;
    }
    std::stringstream ss;
    ss << f.rdbuf();
    std::string body = ss.str();
    json j = json::parse(body, nullptr, false);
    if (has_prio && j.is_object()) {
      try {
        j["priority"] = std::stoi(prio);
      } catch (...) {
        std::fprintf(stderr, "dem: --priority needs an integer\n");
        return 2;
      }
      body = j.dump();
    }
    // --name replaces the file's name, --tag adds to its tags (the daemon validates both)
    if ((has_name || !tags.empty()) && j.is_object()) {
      if (has_name) j["name"] = name;
      if (!tags.empty() && !j["tags"].is_array()) j["tags"] = json::array();
      for (const std::string& t : tags) j["tags"].push_back(t);
      body = j.dump();
    }
    // A local packing file goes up first: the daemon reads no path a client names
    // (api/packing_source.h), so the job then names the upload.
    if (j.is_object() && j["params"].is_object() && j["params"]["packing"].is_string()) {
      if (int rc = upload_job_packing(c, j); rc != 0) return rc;
      body = j.dump();
    }
    httplib::Headers h;
    if (!key.empty()) h.emplace("Idempotency-Key", key);
    auto res = c.cli->Post("/api/v1/jobs", h, body, "application/json");
    if (!res || (res->status != 201 && res->status != 200)) return report(res, "submit", opt);
    json created = json::parse(res->body, nullptr, false);
    std::printf("%s\n", created.value("id", "").c_str());
    return 0;
  }
  const std::string id = args[0];
  if (cmd == "status") {
    auto res = c.cli->Get("/api/v1/jobs/" + id);
    if (!res || res->status != 200) return report(res, "status " + id, opt);
    std::cout << json::parse(res->body, nullptr, false).dump(2) << std::endl;
    return 0;
  }
  if (cmd == "cancel") {
    auto res = c.cli->Delete("/api/v1/jobs/" + id);
    if (!res || (res->status != 200 && res->status != 202)) return report(res, "cancel " + id, opt);
    json j = json::parse(res->body, nullptr, false);
    std::printf("%s %s\n", id.c_str(), j.value("state", "").c_str());
    return 0;
  }
  if (cmd == "watch") return cmd_watch(c, id);
  if (cmd == "fetch") {
    std::string out = ".";
    take_option(args, "--out", &out);
    std::error_code ec;
    fs::create_directories(out, ec);
    int rc = download(c, "/api/v1/jobs/" + id + "/result", fs::path(out) / "result.h5");
    if (rc == 0) rc = download(c, "/api/v1/jobs/" + id + "/result?format=xdmf", fs::path(out) / "result.xdmf");
    if (rc == 0) rc = download(c, "/api/v1/jobs/" + id + "/series", fs::path(out) / "series.json");
    return rc;
  }
  std::fprintf(stderr, "dem: unknown command %s\n", cmd.c_str());
  return 2;
}

}  // namespace server
