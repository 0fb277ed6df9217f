#pragma once
// The core twins as JSON, derived from their field lists in messages.hpp (no Fast DDS here).
#include <nlohmann/json.hpp>

#include "chorus/dds/messages.hpp"

namespace chorus::dds {

/// Every field by its name (as in idl/chorus.idl); NaN and infinities become null (JSON has none).
nlohmann::json fields_json(const EndOfStreamMsg& msg);
/// See fields_json(const EndOfStreamMsg&).
nlohmann::json fields_json(const PolicyParamsMsg& msg);
/// See fields_json(const EndOfStreamMsg&).
nlohmann::json fields_json(const LearnerStatusMsg& msg);
/// See fields_json(const EndOfStreamMsg&).
nlohmann::json fields_json(const ActorStatusMsg& msg);
/// See fields_json(const EndOfStreamMsg&).
nlohmann::json fields_json(const RecorderStatusMsg& msg);

/// A number as JSON: null when not finite.
nlohmann::json json_number(double value);
/// Numbers as a JSON array (non-finite ones null).
nlohmann::json json_numbers(const std::vector<double>& values);

}  // namespace chorus::dds
