// http_front.cc: see http_front.h.
#include "server/http_front.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

namespace server {

namespace {

using Clock = std::chrono::steady_clock;

bool iequals_prefix(const char* p, const char* end, const char* name) {
  for (; *name; ++p, ++name)
    if (p >= end || std::tolower(static_cast<unsigned char>(*p)) != *name) return false;
  return true;
}

// A socket stream that reads no further than `allowed` bytes: exactly the request the guard
// judged, so the next request's bytes stay in the socket for the next judgement. Reads are
// buffered within that allowance (httplib reads the header a byte at a time).
class BoundedStream : public httplib::Stream {
 public:
  BoundedStream(socket_t s, const std::atomic<socket_t>& listener,
                std::chrono::milliseconds read_to, std::chrono::milliseconds write_to)
      : sock_(s), listener_(listener), read_timeout_(read_to), write_timeout_(write_to) {}
  // The next request: n bytes, to be read by `deadline` (a body trickled slower than that is
  // cut off, as a header is).
  void allow(std::size_t n, Clock::time_point deadline) {
    allowed_ = n;
    deadline_ = deadline;
  }
  std::size_t unread_allowance() const { return allowed_ + (end_ - pos_); }

  bool is_readable() const override { return pos_ < end_ || wait(POLLIN, read_timeout_); }
  bool is_writable() const override { return wait(POLLOUT, write_timeout_); }
  ssize_t read(char* ptr, std::size_t size) override {
    if (pos_ == end_) {
      if (allowed_ == 0) return 0;  // the judged request ends here
      if (!wait(POLLIN, read_timeout_)) return -1;
      ssize_t n;
      do {
        n = recv(sock_, buf_, std::min(sizeof buf_, allowed_), 0);
      } while (n < 0 && errno == EINTR);
      if (n <= 0) return n;
      allowed_ -= static_cast<std::size_t>(n);
      pos_ = 0;
      end_ = static_cast<std::size_t>(n);
    }
    std::size_t k = std::min(size, end_ - pos_);
    std::memcpy(ptr, buf_ + pos_, k);
    pos_ += k;
    return static_cast<ssize_t>(k);
  }
  ssize_t write(const char* ptr, std::size_t size) override {
    if (!is_writable()) return -1;
    ssize_t n;
    do {
      n = send(sock_, ptr, size, MSG_NOSIGNAL);
    } while (n < 0 && errno == EINTR);
    return n;
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    if (getpeername(sock_, reinterpret_cast<sockaddr*>(&a), &len) == 0) name(a, len, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    if (getsockname(sock_, reinterpret_cast<sockaddr*>(&a), &len) == 0) name(a, len, ip, port);
  }
  socket_t socket() const override { return sock_; }

 private:
  static void name(const sockaddr_storage& a, socklen_t len, std::string& ip, int& port) {
    char host[NI_MAXHOST], serv[NI_MAXSERV];
    if (getnameinfo(reinterpret_cast<const sockaddr*>(&a), len, host, sizeof host, serv,
                    sizeof serv, NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
      ip = host;
      port = std::atoi(serv);
    }
  }
  // Waits in slices of at most 100 ms, so that a stop of the server or the request's deadline
  // ends the wait soon.
  bool wait(short events, std::chrono::milliseconds timeout) const {
    const auto end = std::min(Clock::now() + timeout, events == POLLIN ? deadline_ : Clock::time_point::max());
    for (;;) {
      if (listener_ == INVALID_SOCKET) return false;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
      if (left.count() <= 0) return false;
      pollfd p{sock_, events, 0};
      int r = poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 100)));
      if (r < 0 && errno != EINTR) return false;
      if (r > 0) return (p.revents & (events | POLLHUP | POLLERR)) != 0;
    }
  }
  socket_t sock_;
  const std::atomic<socket_t>& listener_;  // INVALID_SOCKET once the server stops
  Clock::time_point deadline_ = Clock::time_point::max();
  std::chrono::milliseconds read_timeout_, write_timeout_;
  std::size_t allowed_ = 0;
  char buf_[4096];
  std::size_t pos_ = 0, end_ = 0;
};

// Writes a complete response with a problem+json body and "Connection: close".
void refuse(socket_t sock, int status, const char* title, const std::string& detail) {
  std::string body = std::string("{\"type\":\"urn:demd:problem:request-refused\",\"title\":\"") +
                     title + "\",\"status\":" + std::to_string(status) + ",\"detail\":\"" +
                     detail + "\"}";
  std::string head = "HTTP/1.1 " + std::to_string(status) + " " + title +
                     "\r\nContent-Type: application/problem+json\r\nContent-Length: " +
                     std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n";
  std::string all = head + body;
  pollfd p{sock, POLLOUT, 0};
  std::size_t off = 0;
  while (off < all.size() && poll(&p, 1, 1000) > 0) {
    ssize_t n = send(sock, all.data() + off, all.size() - off, MSG_NOSIGNAL);
    if (n <= 0) break;
    off += static_cast<std::size_t>(n);
  }
}

}  // namespace

// httplib 0.11's CPPHTTPLIB_HEADER_MAX_LENGTH, compiled into Debian's library [bytes]
constexpr std::size_t kHeaderLineMax = 8192;

HeaderVerdict judge_header(const char* data, std::size_t n, const FrontLimits& limits) {
  HeaderVerdict v;
  const char* end = data + n;
  const char* blank = nullptr;
  for (const char* p = data; p + 3 < end; ++p) {
    if (p[0] == '\r' && p[1] == '\n' && p[2] == '\r' && p[3] == '\n') {
      blank = p;
      break;
    }
  }
  if (!blank) {
    v.kind = n > limits.max_header_bytes ? HeaderVerdict::kTooLarge : HeaderVerdict::kIncomplete;
    return v;
  }
  v.header_bytes = static_cast<std::size_t>(blank - data) + 4;
  if (v.header_bytes > limits.max_header_bytes) {
    v.kind = HeaderVerdict::kTooLarge;
    return v;
  }
  // header lines after the request line
  const char* line = static_cast<const char*>(std::memchr(data, '\n', v.header_bytes));
  bool have_length = false;
  while (line && line + 1 < blank) {
    const char* s = line + 1;
    const char* e = static_cast<const char*>(std::memchr(s, '\n', static_cast<std::size_t>(blank + 2 - s)));
    if (!e) break;
    // httplib reads a header line into a buffer of this size and answers a longer one with a
    // bare 400: it is one of the header's limits
    if (static_cast<std::size_t>(e - s) > kHeaderLineMax) {
      v.kind = HeaderVerdict::kTooLarge;
      return v;
    }
    if (iequals_prefix(s, e, "content-encoding:")) {
      v.kind = HeaderVerdict::kEncoded;
      return v;
    }
    if (iequals_prefix(s, e, "transfer-encoding:")) {
      v.kind = HeaderVerdict::kChunked;
      return v;
    }
    if (iequals_prefix(s, e, "content-length:")) {
      const char* q = s + 15;
      while (q < e && (*q == ' ' || *q == '\t')) ++q;
      unsigned long long len = 0;
      int digits = 0;
      for (; q < e && std::isdigit(static_cast<unsigned char>(*q)); ++q, ++digits)
        len = digits < 19 ? len * 10 + static_cast<unsigned long long>(*q - '0') : ~0ULL;
      while (q < e && (*q == ' ' || *q == '\t' || *q == '\r')) ++q;
      if (digits == 0 || q != e || (have_length && len != v.content_length)) {
        v.kind = HeaderVerdict::kBadLength;
        return v;
      }
      have_length = true;
      v.content_length = static_cast<std::size_t>(len);
    }
    line = e;
  }
  const bool has_body_method = iequals_prefix(data, blank, "post ") ||
                               iequals_prefix(data, blank, "put ") ||
                               iequals_prefix(data, blank, "patch ");
  if (has_body_method && !have_length) {
    v.kind = HeaderVerdict::kNoLength;
    return v;
  }
  v.kind = v.content_length > limits.max_body ? HeaderVerdict::kBodyTooLarge : HeaderVerdict::kOk;
  return v;
}

bool GuardedServer::process_and_close_socket(socket_t sock) {
  const FrontLimits& L = limits_;
  struct Active {
    std::atomic<int>& n;
    explicit Active(std::atomic<int>& c) : n(c) { ++n; }
    ~Active() { --n; }
  } active(active_);
  BoundedStream strm(sock, svr_sock_, std::chrono::milliseconds(10000),
                     std::chrono::milliseconds(5000));
  std::vector<char> peek(L.max_header_bytes + 1);
  bool ok = true;
  for (int count = 0; count < L.max_requests_per_connection && ok; ++count) {
    // Wait for the whole header block, peeking (the bytes stay in the socket for httplib).
    // SO_RCVLOWAT makes poll wake only when more bytes than already seen have arrived.
    const auto start = Clock::now();
    HeaderVerdict v;
    std::size_t seen = 0;
    bool idle = true;  // nothing of this request yet: the keep-alive wait, not the deadline
    ++waiting_;
    for (;;) {
      if (svr_sock_ == INVALID_SOCKET) break;  // the server stops: close at once
      const auto now = Clock::now();
      // the fuller the pool, the less time a slow header may hold a thread of it
      const int busy = active_;
      const auto normal = idle ? L.keep_alive : L.header_deadline;
      const auto deadline = busy * 4 >= L.threads * 3 ? std::min(normal, L.full_header_deadline)
                            : busy * 2 >= L.threads   ? std::min(normal, L.busy_header_deadline)
                                                      : normal;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(start + deadline - now);
      if (left.count() <= 0) break;
      int lowat = static_cast<int>(seen + 1);
      setsockopt(sock, SOL_SOCKET, SO_RCVLOWAT, &lowat, sizeof lowat);
      pollfd p{sock, POLLIN, 0};
      int r = poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 100)));
      if (r < 0 && errno != EINTR) break;
      if (r <= 0) continue;
      ssize_t n = recv(sock, peek.data(), peek.size(), MSG_PEEK | MSG_DONTWAIT);
      if (n == 0) break;  // the client closed
      if (n < 0) {
        if (errno == EAGAIN || errno == EINTR) continue;
        break;
      }
      seen = static_cast<std::size_t>(n);
      idle = false;
      v = judge_header(peek.data(), seen, L);
      if (v.kind != HeaderVerdict::kIncomplete) break;
    }
    --waiting_;
    int one = 1;
    setsockopt(sock, SOL_SOCKET, SO_RCVLOWAT, &one, sizeof one);
    if (v.kind == HeaderVerdict::kIncomplete) {
      if (!idle && svr_sock_ != INVALID_SOCKET) {
        ++refused_;
        refuse(sock, 408, "Request Timeout",
               "the request's header did not arrive within the daemon's deadline");
      }
      break;
    }
    if (v.kind != HeaderVerdict::kOk) {
      ++refused_;
      if (v.kind == HeaderVerdict::kTooLarge)
        refuse(sock, 431, "Request Header Fields Too Large",
               "the request line and headers may have at most " +
                   std::to_string(L.max_header_bytes) + " bytes, one header line at most " +
                   std::to_string(kHeaderLineMax));
      else if (v.kind == HeaderVerdict::kChunked)
        refuse(sock, 411, "Length Required",
               "send the body with a Content-Length (no Transfer-Encoding)");
      else if (v.kind == HeaderVerdict::kNoLength)
        refuse(sock, 411, "Length Required",
               "a POST, PUT or PATCH needs a Content-Length (0 for no body)");
      else if (v.kind == HeaderVerdict::kEncoded)
        refuse(sock, 415, "Unsupported Media Type",
               "send the body uncompressed (no Content-Encoding): a compressed body is not "
               "bounded by its length");
      else if (v.kind == HeaderVerdict::kBadLength)
        refuse(sock, 400, "Bad Request", "the Content-Length header is not one number");
      else
        refuse(sock, 413, "Payload Too Large",
               "the body has " + std::to_string(v.content_length) +
                   " bytes; this daemon accepts at most " + std::to_string(L.max_body) +
                   " (demd --max-body for jobs, --max-packing-bytes for packings)");
      break;
    }
    // the body at no less than 64 KiB/s on top of the header's deadline
    strm.allow(v.header_bytes + v.content_length,
               Clock::now() + L.header_deadline +
                   std::chrono::milliseconds(v.content_length / 64));
    bool closed = false;
    const bool last = count + 1 == L.max_requests_per_connection;
    ok = process_request(strm, last, closed, nullptr);
    // keep the connection only when the request was read exactly to its end
    if (closed || strm.unread_allowance() != 0) break;
  }
  shutdown(sock, SHUT_RDWR);
  close(sock);
  return ok;
}

}  // namespace server
