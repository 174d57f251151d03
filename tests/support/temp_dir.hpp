#pragma once
// A fresh directory under the system temp folder, removed when the test ends.
#include <filesystem>
#include <string>

namespace amrvr::test {

class TempDir {
public:
  explicit TempDir(const std::string& tag = "amrvr");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::filesystem::path operator/(const std::string& p) const { return path_ / p; }

private:
  std::filesystem::path path_;
};

// The whole file as bytes ("" when it cannot be read).
std::string file_bytes(const std::filesystem::path& p);

// Runs a shell command, returns its exit status and captures stdout+stderr into `output`.
int run_command(const std::string& cmd, std::string* output = nullptr);

} // namespace amrvr::test
