// Helpers shared by the libFuzzer targets (test/fuzz/fuzz_*.cpp): the loaders
// that take a path get the input through a per-process temporary file.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace peic::fuzz {

/// A per-process scratch file name with the given extension (".yaml", ".csv", ...),
/// in /dev/shm when it exists (no disk traffic), else $TMPDIR or /tmp.
inline std::string temp_path(const char* ext) {
  const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp");
  return std::string(dir) + "/peic_fuzz_" + std::to_string(getpid()) + ext;
}

/// The scratch file of one target (a function-local static): rewritten with each
/// input, removed at exit.
class ScratchFile {
 public:
  explicit ScratchFile(const char* ext) : path_(temp_path(ext)) {}
  ~ScratchFile() { std::remove(path_.c_str()); }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  const std::string& path() const { return path_; }
  /// Writes the fuzz input (aborts if it cannot: a harness failure, not a finding).
  const std::string& write(const std::uint8_t* data, std::size_t size) const {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (f == nullptr || (size > 0 && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) {
      std::perror(path_.c_str());
      std::abort();
    }
    return path_;
  }

 private:
  std::string path_;
};

}  // namespace peic::fuzz
