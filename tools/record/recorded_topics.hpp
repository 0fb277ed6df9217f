#pragma once
// The topics chorus-record records, as the recording's files name them (DDS side: the raw
// capture's topic list).
#include <vector>

#include "chorus/dds/bus.hpp"
#include "chorus/dds/raw_capture.hpp"
#include "recording.hpp"

namespace chorus::record {

/// One TopicSpec per captured topic (dds::captured_topics(), same order); the EnvSpec is latched.
inline std::vector<TopicSpec> recorded_topics() {
  std::vector<TopicSpec> specs;
  for (const auto& t : dds::captured_topics()) specs.push_back({t.name, t.type_name, t.name == dds::topics::kEnvSpec});
  return specs;
}

}  // namespace chorus::record
