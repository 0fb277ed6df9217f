#include "bench_replay.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "bench_learner.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/dds/recorded_stream.hpp"
#include "chorus/dds/wire_codec.hpp"
#include "chorus/learner_settings.hpp"
#include "chorus/mcap.hpp"

namespace chorus::bench {
namespace {

constexpr std::size_t kBatchSteps = 256;

}  // namespace

std::vector<TransitionBatch> cut_batches(const TransitionBatch& stream, std::size_t size) {
  TransitionBatch header = stream;
  header.clear(0);
  header.actor_id = 1;
  header.epoch = 1;
  std::vector<TransitionBatch> batches;
  for (std::size_t offset = 0; offset < stream.size(); offset += size) {
    TransitionBatch b = header;
    b.first_seq = offset;
    append_steps(b, stream, offset, std::min(stream.size(), offset + size));
    batches.push_back(std::move(b));
  }
  return batches;
}

namespace {

/// Writes the EnvSpec and `batches` to `path` as chorus-record lays them out; returns the
/// uncompressed / compressed chunk bytes.
std::pair<std::uint64_t, std::uint64_t> write_recording(const std::string& path, const dds::EnvSpecMsg& spec,
                                                        const std::vector<TransitionBatch>& batches) {
  mcap::Writer writer(path, mcap::WriterOptions{});
  const auto channel = [&writer](const char* type, const char* topic) {
    return writer.add_channel(writer.add_schema(type, "omgidl", "// chorus-bench: see idl/chorus.idl"), topic, "cdr");
  };
  const std::uint16_t spec_channel = channel("chorus::wire::EnvSpec", dds::topics::kEnvSpec);
  const std::uint16_t batch_channel = channel("chorus::wire::TransitionBatch", dds::topics::kTransitions);
  const dds::CdrBytes spec_bytes = dds::encode(spec);
  writer.write(spec_channel, 0, 0, spec_bytes.data(), spec_bytes.size());
  std::uint64_t time = 1;
  for (const TransitionBatch& batch : batches) {
    const dds::CdrBytes bytes = dds::encode(batch);
    writer.write(batch_channel, time, time, bytes.data(), bytes.size());
    ++time;
  }
  writer.close();
  return {writer.uncompressed_chunk_bytes(), writer.compressed_chunk_bytes()};
}

template <typename Fn>
double seconds_of(Fn&& fn) {
  const auto start = std::chrono::steady_clock::now();
  fn();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

nlohmann::json run_replay_case(std::size_t steps, int repeats, const std::string& work_dir) {
  const std::string text = load_env_config({});
  const auto environment = make_environment("maze", text, 0);
  const auto policy = make_policy("maze", text);
  const std::vector<TransitionBatch> batches = cut_batches(record_stream("maze", text, *policy, steps, 1), kBatchSteps);
  dds::EnvSpecMsg spec;
  spec.actor_id = 1;
  spec.epoch = 1;
  spec.shape = environment->shape();
  spec.config_text = text;
  std::filesystem::create_directories(work_dir);
  const std::string path = work_dir + "/replay-bench.mcap";
  const auto [uncompressed, compressed] = write_recording(path, spec, batches);
  const LearnerOptions options = resolve_learner_options("maze", "paper", {});
  double from_file = 1e300, from_file_signals = 1e300, from_memory = 1e300;
  std::vector<double> theta_file, theta_file_signals, theta_memory;
  const auto replay = [&](bool signals, std::vector<double>& theta) {
    Learner learner(*policy, 0, spec.shape.reward_names.size(), options);
    dds::RecordedStream recording({path});
    recording.set_decode_signals(signals);
    TransitionBatch buffer;
    recording.replay(0, buffer, [&](const TransitionBatch& batch) { learner.consume(batch, spec.shape); });
    theta = learner.theta();
  };
  for (int r = 0; r < repeats; ++r) {
    from_file = std::min(from_file, seconds_of([&] { replay(false, theta_file); }));
    from_file_signals = std::min(from_file_signals, seconds_of([&] { replay(true, theta_file_signals); }));
    from_memory = std::min(from_memory, seconds_of([&] {
      Learner learner(*policy, 0, spec.shape.reward_names.size(), options);
      for (const TransitionBatch& batch : batches) learner.consume(batch, spec.shape);
      theta_memory = learner.theta();
    }));
  }
  const double file_rate = static_cast<double>(steps) / from_file;
  const double signals_rate = static_cast<double>(steps) / from_file_signals;
  const double memory_rate = static_cast<double>(steps) / from_memory;
  const double bytes_per_step = static_cast<double>(std::filesystem::file_size(path)) / static_cast<double>(steps);
  std::printf("replay (maze, paper preset, %zu steps, batch %zu): from the MCAP file %.2f M steps/s (signals "
              "skipped; decoded too: %.2f M steps/s), from memory %.2f M steps/s, ratio %.2f (%.2f); %.2f B/step on "
              "disk, zstd %.1fx; same theta: %s\n",
              steps, kBatchSteps, file_rate / 1e6, signals_rate / 1e6, memory_rate / 1e6, file_rate / memory_rate,
              signals_rate / memory_rate, bytes_per_step, static_cast<double>(uncompressed) / static_cast<double>(compressed),
              theta_file == theta_memory && theta_file_signals == theta_memory ? "yes" : "NO");
  std::filesystem::remove(path);
  return {{"replay_file_steps_per_s", file_rate},
          {"replay_file_with_signals_steps_per_s", signals_rate},
          {"replay_memory_steps_per_s", memory_rate},
          {"replay_file_to_memory_ratio", file_rate / memory_rate},
          {"replay_bytes_per_step", bytes_per_step},
          {"replay_same_theta", theta_file == theta_memory && theta_file_signals == theta_memory}};
}

}  // namespace chorus::bench
