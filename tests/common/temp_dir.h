// temp_dir.h: temporary folders for the tests of api/ and server/: make_temp_dir creates a new,
// empty one, and TempDirTest is a fixture that makes one per test (dir_) and removes it after a
// test that passed (a failed test's folder stays, to be looked at).
#pragma once
#include <stdlib.h>

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>

namespace demd_test {

// A new folder "demd-TAG-XXXXXX" under the system's temporary folder (TMPDIR or /tmp); the
// name is unique across the processes and threads of a parallel ctest. Empty on failure.
inline std::filesystem::path make_temp_dir(const std::string& tag) {
  std::error_code ec;
  const std::filesystem::path base = std::filesystem::temp_directory_path(ec);
  std::string tmpl = ((ec ? std::filesystem::path("/tmp") : base) / ("demd-" + tag + "-XXXXXX")).string();
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  const char* made = ::mkdtemp(buf.data());
  return made ? std::filesystem::path(made) : std::filesystem::path();
}

// Removes a folder and everything in it; a folder that is not there is no error.
inline void remove_temp_dir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir("test").string();
    ASSERT_FALSE(dir_.empty()) << "no temporary folder";
  }
  void TearDown() override {
    if (!HasFailure()) remove_temp_dir(dir_);
  }
  std::string dir_;
};

}  // namespace demd_test
