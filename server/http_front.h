// http_front.h: the daemon's HTTP server: cpp-httplib's, with each request's header read under
// limits that httplib 0.11 lacks, checked on the socket before httplib reads a byte of it.
//
// For every request on a connection (keep-alive included) the header block (request line and
// headers, up to the blank line) must arrive whole within `header_deadline` and be at most
// `max_header_bytes` (one line at most 8192, httplib's own limit); a POST, PUT or PATCH must
// carry a Content-Length, which must be
// within `max_body`; a body sent chunked (no length) or compressed (Content-Encoding, whose
// inflated size no length bounds) is refused. Otherwise the client gets 408, 431, 413, 411 or
// 415 with a problem+json body,
// and the connection is closed before any body is read into memory. So a client that trickles
// its header holds a thread for at most the deadline, which shortens as the server's threads
// fill (1 s when half of them hold a connection, 0.2 s at three quarters, also for clients
// already waiting), and a stop closes waiting connections at once.
//
// Threads: as httplib::Server; `limits` is read by every connection thread and is set before
// listen.
#pragma once
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <cstddef>

namespace server {

struct FrontLimits {
  std::size_t max_header_bytes = 32 * 1024;                     // request line + headers [bytes]
  std::chrono::milliseconds header_deadline{5000};              // for the whole header block
  std::chrono::milliseconds busy_header_deadline{1000};         // half the threads busy
  std::chrono::milliseconds full_header_deadline{200};          // three quarters busy
  std::size_t max_body = std::size_t{1} << 20;                  // Content-Length [bytes]
  int threads = 64;                                             // the server's thread pool
  int max_requests_per_connection = 100;                        // keep-alive
  std::chrono::milliseconds keep_alive{2000};                   // idle wait for the next request
};

class GuardedServer : public httplib::Server {
 public:
  explicit GuardedServer(FrontLimits limits) : limits_(limits) {}
  const FrontLimits& limits() const { return limits_; }
  int waiting_for_headers() const { return waiting_; }
  int connections() const { return active_; }  // being served or waited on, each a thread
  unsigned long long refused() const { return refused_; }  // requests answered 408/411/413/431

 private:
  bool process_and_close_socket(socket_t sock) override;
  FrontLimits limits_;
  std::atomic<int> waiting_{0};
  std::atomic<int> active_{0};
  std::atomic<unsigned long long> refused_{0};
};

// What the guard makes of the bytes a connection has sent so far (exposed for tests).
struct HeaderVerdict {
  enum Kind { kIncomplete, kOk, kTooLarge, kChunked, kNoLength, kEncoded, kBodyTooLarge, kBadLength };
  Kind kind = kIncomplete;
  std::size_t header_bytes = 0;   // with the blank line, when complete
  std::size_t content_length = 0;
};
HeaderVerdict judge_header(const char* data, std::size_t n, const FrontLimits& limits);

}  // namespace server
