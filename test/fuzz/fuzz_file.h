// Helpers of the libFuzzer targets (test/fuzz/README.md).
//
// The loaders under test read files (berm files, YAML, URDF; assimp picks a
// mesh's reader by its extension), so each input is written to a temporary
// file of this process and the loader gets its path. The file is made once
// per target with mkstemps in $TMPDIR (/tmp) and rewritten for every input.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace berm_sim::fuzz {

/// A refusal the target expects (an AssetError, a usage error): printed with
/// BERM_SIM_FUZZ_VERBOSE=1 set (to see why a seed is refused), else dropped.
inline void refused(const std::string& what) {
  static const bool verbose = std::getenv("BERM_SIM_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "refused: %s\n", what.c_str());
}

class FuzzFile {
 public:
  /// `suffix` is the file's extension with its dot (".stl", ".yaml").
  explicit FuzzFile(const std::string& suffix) {
    const char* tmp = std::getenv("TMPDIR");
    path_ = std::string(tmp && *tmp ? tmp : "/tmp") + "/berm_sim_fuzz_XXXXXX" + suffix;
    const int fd = ::mkstemps(path_.data(), static_cast<int>(suffix.size()));
    if (fd < 0) {
      std::perror("berm_sim fuzz: mkstemps");
      std::abort();
    }
    ::close(fd);
  }
  ~FuzzFile() { ::unlink(path_.c_str()); }
  FuzzFile(const FuzzFile&) = delete;
  FuzzFile& operator=(const FuzzFile&) = delete;

  /// Replaces the file's contents with `size` bytes of `data`; returns its path.
  const std::string& write(const std::uint8_t* data, std::size_t size) const {
    const int fd = ::open(path_.c_str(), O_WRONLY | O_TRUNC | O_NOFOLLOW);
    if (fd < 0) {
      std::perror("berm_sim fuzz: open");
      std::abort();
    }
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd, data + done, size - done);
      if (n <= 0) {
        std::perror("berm_sim fuzz: write");
        std::abort();
      }
      done += static_cast<std::size_t>(n);
    }
    ::close(fd);
    return path_;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace berm_sim::fuzz
