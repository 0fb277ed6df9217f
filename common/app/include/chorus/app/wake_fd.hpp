#pragma once
// Wakes a poll() loop (chorus-launch's supervisor) from another thread or a signal handler.
#include <sys/eventfd.h>
#include <unistd.h>

#include <cstdint>

namespace chorus::app {

/// An eventfd a poll() loop waits on beside its other descriptors: notify() makes fd()
/// readable until clear(). notify() is async-signal-safe.
class WakeFd {
 public:
  WakeFd() : fd_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {}
  ~WakeFd() {
    if (fd_ >= 0) ::close(fd_);
  }
  WakeFd(const WakeFd&) = delete;
  WakeFd& operator=(const WakeFd&) = delete;

  /// The descriptor to poll for POLLIN (-1 when eventfd failed: then poll() only times out).
  int fd() const { return fd_; }
  /// Makes fd() readable.
  void notify() const {
    const std::uint64_t one = 1;
    if (fd_ >= 0) (void)!::write(fd_, &one, sizeof one);
  }
  /// Consumes the notifications (after poll() reported fd() readable).
  void clear() const {
    std::uint64_t count = 0;
    if (fd_ >= 0) (void)!::read(fd_, &count, sizeof count);
  }

 private:
  int fd_;
};

}  // namespace chorus::app
