#pragma once
#include <cstdint>
#include <string>

#include "chorus/learner.hpp"

namespace chorus {

/// A learner checkpoint: the Learner's state plus what the learner process adds to it.
struct LearnerCheckpoint {
  std::string task;              ///< task (reward channel) name
  std::string variant;           ///< LearnerOptions::describe() of the run that wrote it
  std::uint32_t param_version = 0;  ///< last published parameter version
  LearnerState state;
};

/// Writes `checkpoint` to `path` atomically: a temporary file in the same directory, fsync,
/// rename over `path`, fsync of the directory. The file holds a format line, the length and
/// a 64-bit FNV-1a checksum of the JSON body, then the body (doubles round-trip exactly).
/// Throws std::runtime_error when the file cannot be written.
void save_checkpoint(const std::string& path, const LearnerCheckpoint& checkpoint);

/// Reads a checkpoint written by save_checkpoint. A missing, truncated or altered file, or a
/// body that is not a checkpoint, throws InputError ("PATH: what is wrong"); nothing is
/// half-loaded.
LearnerCheckpoint load_checkpoint(const std::string& path);

/// 64-bit FNV-1a hash of `bytes` (the checkpoint checksum).
std::uint64_t fnv1a64(const std::string& bytes);

}  // namespace chorus
