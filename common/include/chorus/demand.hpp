#pragma once
// Always-on invariants (Release builds keep them, unlike assert).
#include <stdexcept>
#include <string>

namespace chorus {

/// A broken invariant: a bug in chorus, not bad input (that is InputError).
class InvariantError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace detail {
[[noreturn]] inline void invariant_failed(const char* condition, const std::string& what, const char* file, int line) {
  throw InvariantError(std::string(file) + ":" + std::to_string(line) + ": invariant '" + condition +
                       "' broken: " + what);
}
}  // namespace detail

}  // namespace chorus

/// Throws chorus::InvariantError naming the condition, `what`, the file and the line unless
/// `condition` holds; in every build type.
#define CHORUS_DEMAND(condition, what)                                                   \
  do {                                                                                   \
    if (!(condition)) ::chorus::detail::invariant_failed(#condition, what, __FILE__, __LINE__); \
  } while (false)
