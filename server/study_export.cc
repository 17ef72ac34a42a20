// study_export.cc: see study_export.h.
#include "server/study_export.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "api/hdf5_io.h"

namespace server::study {

using nlohmann::json;

namespace {

std::string cell_text(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  return v.dump();  // numbers as the shortest text that reads back to the same value
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

// A column is numeric when every cell it has is a number (booleans are not).
bool numeric_column(const Table& t, size_t c) {
  for (const auto& row : t.rows) {
    const json& v = row[c];
    if (!v.is_null() && !v.is_number()) return false;
  }
  return true;
}

}  // namespace

std::string table_csv(const Table& t) {
  std::string out;
  for (size_t c = 0; c < t.columns.size(); ++c) {
    const auto& col = t.columns[c];
    out += (c ? "," : "") + csv_field(col.unit.empty() ? col.name : col.name + " [" + col.unit + "]");
  }
  out += "\r\n";
  for (const auto& row : t.rows) {
    for (size_t c = 0; c < row.size(); ++c) out += (c ? "," : "") + csv_field(cell_text(row[c]));
    out += "\r\n";
  }
  return out;
}

std::string h5_column_name(const std::string& column) {
  std::string s = column;
  if (!s.empty() && s[0] == '/') s.erase(0, 1);
  for (char& ch : s) {
    if (ch == '/') ch = '.';
  }
  return s.empty() ? "_" : s;
}

std::string table_h5(const Table& t, const std::string& study_id, const std::string& study_name) {
  namespace h5 = api::h5;
  h5::H5Lock lock;
  try {
    // the core driver without a backing store: the file lives in memory only
    h5::Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate");
    h5::check(H5Pset_fapl_core(fapl, 1 << 16, 0), "H5Pset_fapl_core");
    h5::Hid file(H5Fcreate("study_table.h5", H5F_ACC_TRUNC, H5P_DEFAULT, fapl), H5Fclose,
                 "cannot create the table file");
    h5::attr_string(file, "format", "demd-study-table");
    h5::attr_string(file, "study_id", study_id);
    h5::attr_string(file, "study_name", study_name);
    h5::Hid group = h5::create_group(file, "table", true);
    const hsize_t n = t.rows.size();
    for (size_t c = 0; c < t.columns.size(); ++c) {
      const TableColumn& col = t.columns[c];
      std::string name = h5_column_name(col.name);
      while (H5Lexists(group, name.c_str(), H5P_DEFAULT) > 0) name += "_";  // two columns alike
      if (numeric_column(t, c)) {
        std::vector<double> v;
        for (const auto& row : t.rows)
          v.push_back(row[c].is_null() ? std::numeric_limits<double>::quiet_NaN() : row[c].get<double>());
        h5::write_vector(group, name, v, col.unit);
      } else {
        std::vector<std::string> s;
        size_t len = 1;
        for (const auto& row : t.rows) {
          s.push_back(cell_text(row[c]));
          len = std::max(len, s.back().size());
        }
        std::string buf(len * s.size(), '\0');
        for (size_t i = 0; i < s.size(); ++i) buf.replace(i * len, s[i].size(), s[i]);
        h5::Hid type = h5::string_type(len);
        h5::Hid space(H5Screate_simple(1, &n, nullptr), H5Sclose, "H5Screate_simple");
        h5::Hid ds(H5Dcreate2(group, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                   H5Dclose, "cannot create dataset " + name);
        if (n > 0)
          h5::check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()),
                    "cannot write dataset " + name);
        h5::attr_string(ds, "units", col.unit);
      }
      h5::Hid ds(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose, "no dataset " + name);
      h5::attr_string(ds, "name", col.name);
      h5::attr_string(ds, "kind", col.kind);
    }
    h5::check(H5Fflush(file, H5F_SCOPE_GLOBAL), "H5Fflush");
    const ssize_t size = H5Fget_file_image(file, nullptr, 0);
    if (size <= 0) h5::fail("H5Fget_file_image");
    std::string image(static_cast<size_t>(size), '\0');
    if (H5Fget_file_image(file, image.data(), image.size()) != size) h5::fail("H5Fget_file_image");
    return image;
  } catch (const h5::Error& e) {
    throw std::runtime_error(std::string("HDF5: ") + e.what());
  }
}

}  // namespace server::study
