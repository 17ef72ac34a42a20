// client.h: the `dem` subcommands that talk to a running demd (submit, status, watch, cancel,
// fetch, list), and a Server-Sent Events parser.
//
// Threads: everything here runs on the CLI's main thread; nothing is shared.
#pragma once
#include <functional>
#include <string>
#include <vector>

namespace server {

// Incremental text/event-stream parser: feed() any chunks, on_event fires per complete event.
class SseParser {
 public:
  struct Message {
    std::string id;      // empty when the event had no id line
    std::string event;   // "message" when no event line
    std::string data;
  };
  explicit SseParser(std::function<void(const Message&)> on_event) : on_event_(std::move(on_event)) {}
  void feed(const char* data, size_t n);
  const std::string& last_id() const { return last_id_; }

 private:
  void line(const std::string& l);
  std::function<void(const Message&)> on_event_;
  std::string buf_;
  Message cur_;
  bool has_data_ = false;
  std::string last_id_;
};

struct ClientOptions {
  std::string url = "http://127.0.0.1:8080";  // DEMD_URL, then --server
  std::string token;                          // DEMD_TOKEN
};

// True for the subcommands handled here.
bool is_client_command(const std::string& cmd);

// Runs `dem CMD ARGS...` (args without "dem" and CMD). Returns the process exit status:
// 0 success, 1 the server said no / the job did not succeed, 2 usage error, 3 no connection.
int run_client_command(const std::string& cmd, std::vector<std::string> args);

std::string client_usage();

}  // namespace server
