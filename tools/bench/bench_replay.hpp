#pragma once
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "chorus/transition.hpp"

namespace chorus::bench {

/// chorus-bench's "replay" case: a fixed-behavior maze stream of `steps` steps in batches of
/// 256, written to an MCAP file in `work_dir` as chorus-record writes it (CDR payloads, zstd
/// chunks), then learned three ways side by side, alternating, best of `repeats`: from the file
/// (read, decompress, CRC, decode without the raw signals: what chorus-learner --offline does
/// without --reward), from the file decoding the signals too, and from the same batches in
/// memory. Prints the rates, their ratio and the bytes per step on disk; returns
/// them as JSON fields (replay_*). Both learners must end with the same θ.
/// `stream` cut into batches of `size` steps, as one actor (id 1, epoch 1) would publish them.
std::vector<TransitionBatch> cut_batches(const TransitionBatch& stream, std::size_t size);

nlohmann::json run_replay_case(std::size_t steps, int repeats, const std::string& work_dir);

}  // namespace chorus::bench
