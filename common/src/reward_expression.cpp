#include "chorus/reward_expression.hpp"

#include <muParser.h>

namespace chorus {
namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : ", ") + name;
  return text;
}

}  // namespace

struct RewardExpression::Parser {
  mu::Parser parser;
  std::vector<double> values;  ///< the variables muParser reads (stable addresses)
};

RewardExpression::RewardExpression(std::string text, std::vector<std::string> signal_names)
    : text_(std::move(text)), names_(std::move(signal_names)), parser_(std::make_unique<Parser>()) {
  parser_->values.assign(names_.size(), 0.0);
  const std::string where = "reward expression '" + text_ + "'";
  try {
    for (std::size_t i = 0; i < names_.size(); ++i) parser_->parser.DefineVar(names_[i], &parser_->values[i]);
    parser_->parser.SetExpr(text_);
    (void)parser_->parser.Eval();  // parses now, so a bad expression fails here
  } catch (const mu::Parser::exception_type& e) {
    const std::string position = "at position " + std::to_string(e.GetPos());
    if (e.GetCode() == mu::ecUNASSIGNABLE_TOKEN)
      throw InputError(where + ": unknown signal '" + e.GetToken() + "' " + position +
                       " (signals: " + joined(names_) + ")");
    throw InputError(where + ": " + e.GetMsg() + " (" + position + ")");
  }
}

RewardExpression::~RewardExpression() = default;
RewardExpression::RewardExpression(RewardExpression&&) noexcept = default;
RewardExpression& RewardExpression::operator=(RewardExpression&&) noexcept = default;

double RewardExpression::evaluate(const double* signals) {
  std::copy(signals, signals + names_.size(), parser_->values.begin());
  return parser_->parser.Eval();
}

bool append_reward_channel(TransitionBatch& batch, RewardExpression& reward) {
  const std::size_t n = batch.size(), width = reward.signal_names().size();
  if (batch.num_signals != width || batch.signals.size() != n * width || batch.rewards.size() != n * batch.num_rewards)
    return false;
  const std::size_t old_width = batch.num_rewards;
  thread_local std::vector<double> rewards;  // swapped with the batch's: no allocation once warm
  rewards.resize(n * (old_width + 1));
  for (std::size_t i = 0; i < n; ++i) {
    std::copy(batch.reward(i), batch.reward(i) + old_width, rewards.begin() + static_cast<std::ptrdiff_t>(i * (old_width + 1)));
    rewards[i * (old_width + 1) + old_width] = reward.evaluate(batch.signals.data() + i * width);
  }
  batch.rewards.swap(rewards);
  batch.num_rewards = static_cast<std::uint32_t>(old_width + 1);
  return true;
}

}  // namespace chorus
