#pragma once
#include <cstdint>
#include <string>

#include "chorus/dds/messages.hpp"

namespace chorus::test {

/// A small maze EnvSpec of actor `actor_id`, epoch `epoch`, flow `flow` (the services' unit tests).
inline dds::EnvSpecMsg spec_of(std::uint64_t actor_id, std::uint32_t epoch, const std::string& flow = "lossless") {
  dds::EnvSpecMsg spec;
  spec.actor_id = actor_id;
  spec.epoch = epoch;
  spec.shape.name = "maze";
  spec.shape.reward_names = {"goal0", "goal1"};
  spec.config_text = "maze text";
  spec.flow = flow;
  return spec;
}

}  // namespace chorus::test
