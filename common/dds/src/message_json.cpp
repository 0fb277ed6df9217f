#include "chorus/dds/message_json.hpp"

#include <cmath>

namespace chorus::dds {
namespace {

nlohmann::json json_value(double value) { return json_number(value); }
nlohmann::json json_value(const std::vector<double>& values) { return json_numbers(values); }
template <class T>
nlohmann::json json_value(const T& value) {
  return nlohmann::json(value);
}

}  // namespace

nlohmann::json json_number(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

nlohmann::json json_numbers(const std::vector<double>& values) {
  nlohmann::json out = nlohmann::json::array();
  for (double v : values) out.push_back(json_number(v));
  return out;
}

#define CHORUS_JSON_FIELD(name) out[#name] = json_value(msg.name);
#define CHORUS_FIELDS_JSON(Msg, FIELDS)          \
  nlohmann::json fields_json(const Msg& msg) {   \
    nlohmann::json out = nlohmann::json::object(); \
    FIELDS(CHORUS_JSON_FIELD)                    \
    return out;                                  \
  }

CHORUS_FIELDS_JSON(EndOfStreamMsg, CHORUS_END_OF_STREAM_FIELDS)
CHORUS_FIELDS_JSON(PolicyParamsMsg, CHORUS_POLICY_PARAMS_FIELDS)
CHORUS_FIELDS_JSON(LearnerStatusMsg, CHORUS_LEARNER_STATUS_FIELDS)
CHORUS_FIELDS_JSON(ActorStatusMsg, CHORUS_ACTOR_STATUS_FIELDS)
CHORUS_FIELDS_JSON(RecorderStatusMsg, CHORUS_RECORDER_STATUS_FIELDS)

}  // namespace chorus::dds
