#pragma once
#include <nlohmann/json.hpp>

#include "chorus.h"

namespace chorus::monitor {

/// The wire sample as JSON, field names as in idl/chorus.idl, arrays in full.
nlohmann::json to_json(const chorus::wire::EnvSpec& sample);
/// The wire sample as JSON (see above).
nlohmann::json to_json(const chorus::wire::TransitionBatch& sample);
/// The wire sample as JSON (see above).
nlohmann::json to_json(const chorus::wire::EndOfStream& sample);
/// The wire sample as JSON (see above).
nlohmann::json to_json(const chorus::wire::PolicyParams& sample);
/// The wire sample as JSON (see above).
nlohmann::json to_json(const chorus::wire::LearnerStatus& sample);
/// The wire sample as JSON (see above).
nlohmann::json to_json(const chorus::wire::ActorStatus& sample);
/// The wire sample as JSON (see above).
nlohmann::json to_json(const chorus::wire::RecorderStatus& sample);

}  // namespace chorus::monitor
