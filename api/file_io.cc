// file_io.cc: see file_io.h.
#include "api/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace api {

bool make_dirs(const std::string& path) {
  std::string cur;
  std::stringstream ss(path);
  std::string part;
  if (!path.empty() && path[0] == '/') cur = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    if (mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) return false;
  }
  return true;
}

bool write_atomic(const std::string& path, const std::string& data, bool sync) {
  const std::string tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return false;
  bool ok = std::fwrite(data.data(), 1, data.size(), f) == data.size();
  ok = std::fflush(f) == 0 && ok;
  if (sync) ok = fsync(fileno(f)) == 0 && ok;
  ok = std::fclose(f) == 0 && ok;
  if (!ok) {
    std::remove(tmp.c_str());
    return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

bool write_atomic_shared(const std::string& path, const std::string& data) {
  std::string tmp = path + ".tmp-XXXXXX";
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) return false;
  bool ok = true;
  for (std::size_t done = 0; ok && done < data.size();) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  ok = ::fsync(fd) == 0 && ok;
  ok = ::close(fd) == 0 && ok;
  if (ok) ok = std::rename(tmp.c_str(), path.c_str()) == 0;
  if (!ok) std::remove(tmp.c_str());
  return ok;
}

bool read_file(const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return false;
  *out = ss.str();
  return true;
}

void sync_file_system(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    if (::syncfs(fd) != 0) ::sync();
    ::close(fd);
  } else {
    ::sync();
  }
}

namespace {

void set_err(std::string* err, const std::string& msg) {
  if (err) *err = msg;
}

std::string too_large(const std::string& path, std::uint64_t size, std::uint64_t max_bytes) {
  return path + ": " + std::to_string(size) + " bytes, more than the " +
         std::to_string(max_bytes) + " bytes a packing may have";
}

bool check_stat(const std::string& path, const struct stat& st, std::uint64_t max_bytes,
                std::string* err) {
  if (!S_ISREG(st.st_mode)) {
    set_err(err, path + ": not a regular file");
    return false;
  }
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    set_err(err, too_large(path, static_cast<std::uint64_t>(st.st_size), max_bytes));
    return false;
  }
  return true;
}

}  // namespace

bool check_regular_file(const std::string& path, std::uint64_t max_bytes, std::string* err) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) {
    set_err(err, path + ": " + std::strerror(errno));
    return false;
  }
  return check_stat(path, st, max_bytes, err);
}

bool read_regular_file(const std::string& path, std::uint64_t max_bytes, std::string* out,
                       std::string* err) {
  // O_NONBLOCK: opening a FIFO with no writer, or a device, returns at once instead of waiting;
  // the fstat below then refuses anything but a regular file (on which O_NONBLOCK is a no-op).
  int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) {
    set_err(err, path + ": " + (errno == ELOOP ? std::string("a symbolic link")
                                               : std::string(std::strerror(errno))));
    return false;
  }
  struct stat st {};
  bool ok = fstat(fd, &st) == 0;
  if (!ok) set_err(err, path + ": " + std::strerror(errno));
  ok = ok && check_stat(path, st, max_bytes, err);
  std::string data;
  if (ok) {
    // Read to the end but never past the cap: a file that grows while it is read is cut off
    // with an error, not followed.
    data.reserve(static_cast<std::size_t>(st.st_size));
    char buf[65536];
    for (;;) {
      ssize_t n = read(fd, buf, sizeof buf);
      if (n < 0) {
        if (errno == EINTR) continue;
        set_err(err, path + ": read error: " + std::strerror(errno));
        ok = false;
        break;
      }
      if (n == 0) break;
      if (data.size() + static_cast<std::size_t>(n) > max_bytes) {
        set_err(err, too_large(path, data.size() + static_cast<std::size_t>(n), max_bytes));
        ok = false;
        break;
      }
      data.append(buf, static_cast<std::size_t>(n));
    }
  }
  close(fd);
  if (ok) *out = std::move(data);
  return ok;
}

std::string fnv1a_hex(const std::string& bytes) {
  unsigned long long h = 14695981039346656037ULL;  // the 64-bit offset basis
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", h);
  return buf;
}

}  // namespace api
