#pragma once
#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "chorus/dds/messages.hpp"
#include "console.hpp"

namespace chorus {

/// The latest status of every actor and learner, as the progress table shows it.
struct ProgressView {
  std::map<std::uint64_t, std::vector<std::string>> task_names;  ///< per actor, from its EnvSpec
  std::map<std::uint64_t, dds::ActorStatusMsg> actors;           ///< by actor id
  std::map<std::string, dds::LearnerStatusMsg> learners;         ///< by task
};

/// The progress table of `view` (the monitor's Table and number formats).
std::string render_progress(const ProgressView& view);

/// Prints render_progress() of the status topics on the launch's domain (`vars` domain and
/// profiles) every `period` seconds until `done`.
void progress_loop(const std::map<std::string, std::string>& vars, double period, const std::atomic<bool>& done,
                   Console& console);

}  // namespace chorus
