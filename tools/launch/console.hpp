#pragma once
#include <cstdio>
#include <mutex>
#include <string>

namespace chorus {

/// Output lines of every child (and of the launcher) go through here, prefixed, never
/// interleaved mid-line.
class Console {
 public:
  /// Prefixes are padded to `width` characters.
  explicit Console(std::size_t width) : width_(width) {}
  /// One line "[who   ] text".
  void line(const std::string& who, const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::fprintf(stdout, "[%-*s] %s\n", static_cast<int>(width_), who.c_str(), text.c_str());
    std::fflush(stdout);
  }
  /// A block of lines as it is.
  void block(const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::fputs(text.c_str(), stdout);
    std::fflush(stdout);
  }

 private:
  std::mutex mutex_;
  std::size_t width_;
};

}  // namespace chorus
