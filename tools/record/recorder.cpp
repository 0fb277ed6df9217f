#include "recorder.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <optional>

#include "chorus/app/support.hpp"
#include "chorus/app/timing.hpp"
#include "chorus/dds/raw_capture.hpp"
#include "chorus/dds/wire_codec.hpp"
#include "chorus/environment.hpp"
#include "chorus/version.hpp"
#include "recording.hpp"

namespace chorus::record {

namespace {

using app::Clock;
using app::seconds_since;

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

std::vector<TopicSpec> topic_specs() {
  std::vector<TopicSpec> specs;
  for (const auto& t : dds::captured_topics()) specs.push_back({t.name, t.type_name, t.name == dds::topics::kEnvSpec});
  return specs;
}

/// The loop's state: capture, files, stream progress and the figures of the status line.
struct Session {
  Session(const RecorderConfig& config, SinkOptions sink_options, dds::Notifier& wake)
      : capture(dds::ParticipantConfig{config.dds.domain, config.dds.profiles, "chorus.participant", "chorus-record", config.dds.system}),
        sink(std::move(sink_options), topic_specs()),
        notifier(wake) {}
  dds::RawCapture capture;
  RecordingSink sink;
  dds::Notifier& notifier;  ///< the Recorder's: samples, matches and Stop()
  StreamTracker tracker;
  dds::RawSample sample;
  std::optional<dds::FlowMode> flow;
  std::string flow_name;             ///< the EnvSpec's flow, for the status
  std::uint64_t actor_steps = 0;     ///< the followed actor's last reported step count
  const std::uint64_t recorder_id = app::derive_process_id();
  std::uint64_t window_steps = 0;    ///< tracker.steps() at the previous status sample
  Clock::time_point window_start = Clock::now();
  bool transitions_matched = false;
  Clock::time_point start = Clock::now();
  Clock::time_point last_transition = Clock::now();
};

const std::size_t kEnvSpec = 0, kTransitions = 1, kEndOfStream = 2, kActorStatus = 5;

/// Writes every waiting sample of every subscribed topic; returns the number written.
std::size_t drain(Session& s) {
  std::size_t written = 0;
  for (std::size_t topic = 0; topic < dds::captured_topics().size(); ++topic) {
    while (s.capture.take(topic, s.sample)) {
      s.sink.write(topic, now_ns(), static_cast<std::uint64_t>(s.sample.source_time_ns), s.sample.payload);
      ++written;
      const auto& p = s.sample.payload;
      if (topic == kTransitions) {
        if (auto header = peek_batch(p.data(), p.size())) s.tracker.on_batch(*header);
        s.last_transition = Clock::now();
      } else if (topic == kEndOfStream) {
        if (auto end = peek_end_of_stream(p.data(), p.size())) s.tracker.on_end(*end);
      } else if (topic == kActorStatus) {
        dds::ActorStatusMsg status;
        dds::decode(p, status);
        if (status.actor_id == s.tracker.actor_id()) s.actor_steps = status.steps;
      } else if (topic == kEnvSpec && !s.flow) {
        dds::EnvSpecMsg spec;
        dds::decode(p, spec);
        s.flow = dds::parse_flow_mode(spec.flow);
        s.flow_name = spec.flow;
        s.capture.subscribe(kTransitions, *s.flow, &s.notifier);
        spdlog::info("recording chorus/transitions of actor {:x} ({} flow, env {}) into {}", spec.actor_id,
                     spec.flow, spec.shape.name, s.sink.files().back());
      }
    }
  }
  return written;
}

void print_status(const Session& s, const char* what) {
  const double elapsed = std::max(seconds_since(s.start), 1e-9);
  const double steps = static_cast<double>(s.tracker.steps());
  const double ratio = s.sink.compression_ratio();
  std::fprintf(stderr,
               "chorus-record: %s %llu steps (next seq %llu%s), %.3f M steps/s, %llu messages, %zu file(s), "
               "%.2f MB, %.2f B/step, compression %.2fx, %llu gaps (%llu steps missed)\n",
               what, static_cast<unsigned long long>(s.tracker.steps()),
               static_cast<unsigned long long>(s.tracker.next_seq()),
               s.tracker.ended() ? (" of " + std::to_string(s.tracker.total_steps())).c_str() : "",
               steps / elapsed / 1e6, static_cast<unsigned long long>(s.sink.messages()), s.sink.files().size(),
               static_cast<double>(s.sink.bytes()) / 1e6, steps > 0 ? static_cast<double>(s.sink.bytes()) / steps : 0.0,
               ratio, static_cast<unsigned long long>(s.tracker.gaps()),
               static_cast<unsigned long long>(s.tracker.steps_missed()));
}

/// Publishes the recorder's status sample (state: waiting, recording, finished or failed).
void publish_status(Session& s, const RecorderConfig& config, const std::string& state) {
  dds::RecorderStatusMsg m;
  m.recorder_id = s.recorder_id;
  m.state = state;
  m.actor_id = s.tracker.actor_id();
  m.epoch = s.tracker.epoch();
  m.flow = s.flow_name;
  m.compression = config.compression;
  m.files = static_cast<std::uint32_t>(s.sink.files().size());
  m.file = s.sink.files().back();
  m.bytes_written = s.sink.bytes();
  m.messages = s.sink.messages();
  for (const auto& topic : dds::captured_topics()) m.channel_names.push_back(topic.name);
  m.channel_messages = s.sink.topic_messages();
  m.steps = s.tracker.steps();
  m.next_seq = s.tracker.next_seq();
  const double window = seconds_since(s.window_start);
  m.steps_per_second = window > 0 ? static_cast<double>(m.steps - s.window_steps) / window : 0.0;
  s.window_steps = m.steps;
  s.window_start = Clock::now();
  m.lag_steps = s.actor_steps > m.next_seq ? s.actor_steps - m.next_seq : 0;
  m.gaps = s.tracker.gaps();
  m.steps_missed = s.tracker.steps_missed();
  m.compression_ratio = s.sink.compression_ratio();
  m.finished = state == "finished" || state == "failed";
  m.version = version_id();
  if (!s.capture.publish_status(m)) spdlog::warn("the recorder status sample was refused by the middleware");
}

}  // namespace

void RecorderConfig::validate() const {
  dds.validate(dds::kMaxDomainId);
  mcap::parse_compression(compression);
  dds::check_system_name(dds.system);
  if (split_size_mb != 0) check_range("--split-size", split_size_mb, 1, 1e6, RangeEnds::kClosed, "MB (or 0: no split)");
  if (split_seconds != 0)
    check_range("--split-seconds", split_seconds, 1, 1e7, RangeEnds::kClosed, "seconds (or 0: no split)");
  check_fields(*this);
  if (out.empty()) throw InputError("--out DIR is required");
}

Recorder::Recorder(RecorderConfig config) : config_(std::move(config)) { config_.validate(); }

int Recorder::Run() {
  SinkOptions options;
  options.dir = config_.out;
  options.writer.compression = mcap::parse_compression(config_.compression);
  options.writer.chunk_size = static_cast<std::size_t>(config_.chunk_kb) * 1024;
  options.writer.zstd_level = config_.zstd_level;
  options.writer.background = !config_.inline_writes;
  options.writer.library = "chorus-record";
  options.split_bytes = static_cast<std::uint64_t>(config_.split_size_mb * 1e6);
  options.split_seconds = config_.split_seconds;
  Session s(config_, options, notifier_);
  for (std::size_t topic : {std::size_t{0}, std::size_t{2}, std::size_t{3}, std::size_t{4}, std::size_t{5}})
    s.capture.subscribe(topic, dds::FlowMode::kRealtime, &s.notifier);
  spdlog::info("waiting for an actor on domain {} (writing {})", config_.dds.domain, s.sink.files().back());
  Clock::time_point last_status = Clock::now(), last_flush = Clock::now();
  int code = 0;
  try {
    while (!stop_.load()) {
      s.notifier.wait_for(std::chrono::milliseconds(50));  // 50 ms gathers samples; Stop() wakes it at once
      drain(s);
      if (!s.transitions_matched && s.capture.matched(kTransitions) > 0) {
        s.transitions_matched = true;
        spdlog::info("matched the actor's transition writer");
      }
      if (!s.flow && config_.wait_timeout > 0 && seconds_since(s.start) > config_.wait_timeout) {
        spdlog::error("no actor (EnvSpec) on domain {} within --wait-timeout {} s", config_.dds.domain, config_.wait_timeout);
        code = 3;
        break;
      }
      if (seconds_since(last_flush) >= config_.flush_seconds) {
        s.sink.flush();
        last_flush = Clock::now();
      }
      if (seconds_since(last_status) >= config_.dds.status_period) {
        print_status(s, "recorded");
        publish_status(s, config_, s.flow ? "recording" : "waiting");
        last_status = Clock::now();
      }
      if (!config_.until_end) continue;
      if (s.tracker.complete()) break;
      if (s.tracker.ended() && s.flow == dds::FlowMode::kRealtime && seconds_since(s.last_transition) > config_.end_grace) {
        spdlog::warn("end of stream: {} steps before it never arrived (realtime flow)",
                     s.tracker.total_steps() - std::min(s.tracker.total_steps(), s.tracker.steps()));
        break;
      }
    }
    drain(s);
    s.sink.close();
  } catch (const mcap::McapError& e) {
    spdlog::error("recording failed: {}", e.what());
    publish_status(s, config_, "failed");
    return 1;
  }
  print_status(s, s.tracker.complete() ? "done: end of stream," : "stopped:");
  publish_status(s, config_, "finished");
  for (std::size_t t = 0; t < 6; ++t) spdlog::debug("topic {} matched {}", t, s.capture.matched(t));
  for (const std::string& file : s.sink.files()) std::fprintf(stderr, "chorus-record: wrote %s\n", file.c_str());
  return code;
}

}  // namespace chorus::record
