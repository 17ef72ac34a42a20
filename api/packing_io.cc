// packing_io.cc: CSV and result-file packings (see packing_io.h).
#include "api/packing_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "api/file_io.h"
#include "api/result_file.h"
#include "core/frame.h"

namespace api {
namespace {

void set_err(std::string* err, const std::string& msg) {
  if (err) *err = msg;
}

std::string trim(const std::string& s) {
  std::size_t b = s.find_first_not_of(" \t\r\n\v\f");
  if (b == std::string::npos) return "";
  std::size_t e = s.find_last_not_of(" \t\r\n\v\f");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos
                                                                     : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string unquote(const std::string& s) {
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') return trim(s.substr(1, s.size() - 2));
  return s;
}

// Shortened for messages.
std::string quoted(const std::string& s) {
  std::string t = s.size() > 40 ? s.substr(0, 40) + "..." : s;
  std::string out;
  for (char c : t) out += (static_cast<unsigned char>(c) < 0x20) ? '?' : c;
  return "\"" + out + "\"";
}

enum class Num { kOk, kEmpty, kNotNumber, kNotFinite, kRange };

Num parse_double(const std::string& s, double* v) {
  if (s.empty()) return Num::kEmpty;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (*b == '+') ++b;
  if (b == e || *b == '+' || (*b == '-' && b + 1 == e)) return Num::kNotNumber;
  auto res = std::from_chars(b, e, *v);
  if (res.ec == std::errc::result_out_of_range) return Num::kRange;
  if (res.ec != std::errc() || res.ptr != e) return Num::kNotNumber;
  if (!std::isfinite(*v)) return Num::kNotFinite;
  return Num::kOk;
}

const char* kCols[4] = {"x", "y", "z", "r"};

int column_of(const std::string& name) {
  for (int k = 0; k < 4; ++k)
    if (name == kCols[k]) return k;
  return -1;
}

}  // namespace

bool read_packing_csv(const std::string& path, Packing* packing, std::string* err,
                      const PackingReadOptions& options) {
  std::string text;
  if (options.regular_only) {
    if (!read_regular_file(path, options.max_bytes, &text, err)) return false;
  } else {
    // Local paths as the CLI's user gives them (a pipe from a process substitution works), still
    // never more than max_bytes.
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      set_err(err, path + ": cannot open: " + std::strerror(errno));
      return false;
    }
    char buf[65536];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
      if (text.size() + static_cast<std::size_t>(in.gcount()) > options.max_bytes) {
        set_err(err, path + ": more than the " + std::to_string(options.max_bytes) +
                         " bytes a packing may have");
        return false;
      }
      text.append(buf, static_cast<std::size_t>(in.gcount()));
    }
    if (in.bad()) {
      set_err(err, path + ": read error");
      return false;
    }
  }
  return parse_packing_csv(text, path, packing, err, options.quote_content);
}

bool parse_packing_csv(std::string text, const std::string& path, Packing* packing,
                       std::string* err, bool quote_content) {
  // what a message may show of a field: the text itself, or where it stands only
  auto show = [quote_content](const std::string& s) {
    return quote_content ? quoted(s) : std::string("the value");
  };
  try {
    if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
    if (text.find('\0') != std::string::npos) {
      set_err(err, path + ": not a text file (contains NUL bytes)");
      return false;
    }
    auto where = [&path](std::size_t line) { return path + ":" + std::to_string(line) + ": "; };

    Packing out;
    std::array<int, 4> field_of{-1, -1, -1, -1};  // column (x,y,z,r) -> field position
    std::size_t nfields = 0, header_line = 0, line_no = 0, pos = 0;
    bool have_header = false;
    while (pos <= text.size()) {
      std::size_t nl = text.find('\n', pos);
      std::string line = text.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos);
      pos = nl == std::string::npos ? text.size() + 1 : nl + 1;
      ++line_no;
      std::string t = trim(line);
      if (t.empty() || t[0] == '#') continue;
      std::vector<std::string> f = split_fields(t);
      if (!have_header) {
        double dummy;
        if (parse_double(f[0], &dummy) == Num::kOk) {
          set_err(err, where(line_no) + "no header line: the first line must name the columns " +
                           "x,y,z,r (any order)" +
                           (quote_content ? ", found " + quoted(t) : std::string()));
          return false;
        }
        for (std::size_t k = 0; k < f.size(); ++k) {
          std::string name = unquote(f[k]);
          if (name.empty()) {
            set_err(err, where(line_no) + "empty column name in header (field " +
                             std::to_string(k + 1) + ")");
            return false;
          }
          int c = column_of(name);
          if (c < 0) {
            set_err(err, where(line_no) + "unknown column " +
                             (quote_content ? quoted(name) : "in field " + std::to_string(k + 1)) +
                             " in header; the columns are x,y,z,r");
            return false;
          }
          if (field_of[c] >= 0) {
            set_err(err, where(line_no) + "duplicate column \"" + kCols[c] + "\" in header");
            return false;
          }
          field_of[c] = static_cast<int>(k);
        }
        for (int c = 0; c < 4; ++c)
          if (field_of[c] < 0) {
            set_err(err, where(line_no) + "missing column \"" + kCols[c] +
                             "\" in header; the header must list x,y,z,r");
            return false;
          }
        nfields = f.size();
        header_line = line_no;
        have_header = true;
        continue;
      }
      if (f.size() == nfields) {
        bool all_names = true;
        for (const std::string& s : f) all_names = all_names && column_of(unquote(s)) >= 0;
        if (all_names) {
          set_err(err, where(line_no) + "duplicate header line (the header was on line " +
                           std::to_string(header_line) + "; were two files joined?)");
          return false;
        }
      }
      if (f.size() != nfields) {
        set_err(err, where(line_no) + std::to_string(f.size()) + " field" +
                         (f.size() == 1 ? "" : "s") + ", expected " + std::to_string(nfields) +
                         " (x,y,z,r)");
        return false;
      }
      double v[4];
      for (int c = 0; c < 4; ++c) {
        const std::string& s = f[static_cast<std::size_t>(field_of[c])];
        std::string col = std::string("column ") + kCols[c] + ": ";
        switch (parse_double(s, &v[c])) {
          case Num::kOk: break;
          case Num::kEmpty:
            set_err(err, where(line_no) + col + "empty value");
            return false;
          case Num::kNotNumber:
            set_err(err, where(line_no) + col + show(s) + " is not a number");
            return false;
          case Num::kNotFinite:
            set_err(err, where(line_no) + col + show(s) + " is not finite (NaN or infinity)");
            return false;
          case Num::kRange:
            set_err(err, where(line_no) + col + show(s) + " is out of range");
            return false;
        }
      }
      if (!(v[3] > 0)) {
        set_err(err, where(line_no) + "column r: radius " + show(f[field_of[3]]) +
                         " must be positive");
        return false;
      }
      out.x.push_back(v[0]);
      out.y.push_back(v[1]);
      out.z.push_back(v[2]);
      out.r.push_back(v[3]);
    }
    if (!have_header) {
      set_err(err, path + ":1: empty file: expected a header line x,y,z,r and one grain per line");
      return false;
    }
    if (out.size() == 0) {
      set_err(err, where(header_line) + "no grains after the header");
      return false;
    }
    *packing = std::move(out);
    return true;
  } catch (const std::exception& e) {  // bad_alloc on absurd files
    set_err(err, path + ": " + e.what());
    return false;
  }
}

bool read_packing_h5(const std::string& path, Packing* packing, std::string* err,
                     int frame_index, const PackingReadOptions& options) {
  try {
    // HDF5 reads only the frame it needs, so a result file has no size cap; it must still be a
    // regular file when the request is untrusted (HDF5 would block on a FIFO)
    if (options.regular_only && !check_regular_file(path, UINT64_MAX, err)) return false;
    dem::Frame f;
    if (!read_frame(path, frame_index, &f, err)) return false;
    if (f.size() == 0) {
      set_err(err, path + ": frame " + std::to_string(f.index) + " has no grains");
      return false;
    }
    Packing out;
    out.x = f.x;
    out.y = f.y;
    out.r = f.r;
    out.z.assign(f.size(), 0.0);
    *packing = std::move(out);
    return true;
  } catch (const std::exception& e) {
    set_err(err, path + ": " + e.what());
    return false;
  }
}

bool is_result_file(const std::string& path) {
  return path.size() > 3 && path.compare(path.size() - 3, 3, ".h5") == 0;
}

bool read_packing(const std::string& path, Packing* packing, std::string* err, int h5_frame_index,
                  const PackingReadOptions& options) {
  return is_result_file(path) ? read_packing_h5(path, packing, err, h5_frame_index, options)
                              : read_packing_csv(path, packing, err, options);
}

bool packing_csv_text(const Packing& p, std::string* text, std::string* err) {
  const std::size_t n = p.x.size();
  if (p.y.size() != n || p.z.size() != n || p.r.size() != n) {
    set_err(err, "packing CSV: x, y, z, r have " + std::to_string(n) + ", " +
                     std::to_string(p.y.size()) + ", " + std::to_string(p.z.size()) + ", " +
                     std::to_string(p.r.size()) + " values");
    return false;
  }
  std::string out = "x,y,z,r\n";
  out.reserve(out.size() + n * 80);
  for (std::size_t k = 0; k < n; ++k) {
    if (!(std::isfinite(p.x[k]) && std::isfinite(p.y[k]) && std::isfinite(p.z[k]) &&
          std::isfinite(p.r[k]) && p.r[k] > 0)) {
      set_err(err, "packing CSV: grain " + std::to_string(k) +
                       " has a non-finite value or a radius <= 0");
      return false;
    }
    // std::to_chars: shortest text that reads back to the same double, independent of locale.
    char buf[128];
    char* q = buf;
    const double v[4] = {p.x[k], p.y[k], p.z[k], p.r[k]};
    for (int c = 0; c < 4; ++c) {
      q = std::to_chars(q, buf + sizeof buf, v[c]).ptr;
      *q++ = c < 3 ? ',' : '\n';
    }
    out.append(buf, static_cast<std::size_t>(q - buf));
  }
  *text = std::move(out);
  return true;
}

bool write_packing_csv(const std::string& path, const Packing& p, std::string* err) {
  std::string text;
  if (!packing_csv_text(p, &text, err)) return false;
  if (!write_atomic(path, text)) {
    set_err(err, "cannot write " + path + ": " + std::strerror(errno));
    return false;
  }
  return true;
}

}  // namespace api
