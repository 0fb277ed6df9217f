#pragma once
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "chorus/environment.hpp"
#include "chorus/transition.hpp"

namespace chorus {

/// A task's reward as an expression over an environment's raw signals (EnvShape::signal_names),
/// parsed by muParser: arithmetic, comparisons (1 or 0), `&&`, `||`, `?:`, abs, min, max,
/// sqrt, ... e.g. `100 * (state == 20 && action == 1)` or `dx - 0.01 * effort`.
class RewardExpression {
 public:
  /// Parses `text` over the signals `signal_names`. Throws InputError naming the expression,
  /// the position and the unknown signal (with the known ones), or muParser's reason.
  RewardExpression(std::string text, std::vector<std::string> signal_names);
  ~RewardExpression();
  RewardExpression(RewardExpression&&) noexcept;
  RewardExpression& operator=(RewardExpression&&) noexcept;

  /// The expression as given.
  const std::string& text() const { return text_; }
  /// The reward of one step whose signals are `signals` (signal_names().size() values).
  double evaluate(const double* signals);
  /// The signal names it was parsed over.
  const std::vector<std::string>& signal_names() const { return names_; }

 private:
  struct Parser;
  std::string text_;
  std::vector<std::string> names_;
  std::unique_ptr<Parser> parser_;
};

/// A built-in task of an environment as a named reward expression.
struct TaskExpression {
  std::string name;        ///< the reward channel ("goal0", "forward")
  std::string expression;  ///< its reward over the signals
};

/// Appends a reward channel computed by `reward` from each step's signals to `batch` (the
/// channel count grows by one: the new channel is the last). Returns false, and leaves the
/// batch as it is, when it does not carry the signals `reward` was parsed over.
bool append_reward_channel(TransitionBatch& batch, RewardExpression& reward);

}  // namespace chorus
