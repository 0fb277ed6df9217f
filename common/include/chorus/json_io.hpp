#pragma once
#include <nlohmann/json.hpp>

#include "chorus/learner.hpp"

namespace chorus {

/// LearnerCounters as a JSON object, one key per counter (nlohmann's to_json hook, so
/// `json j = counters;` works).
void to_json(nlohmann::json& j, const LearnerCounters& counters);
/// Reads what to_json wrote; throws nlohmann::json::exception for a missing key.
void from_json(const nlohmann::json& j, LearnerCounters& counters);

}  // namespace chorus
