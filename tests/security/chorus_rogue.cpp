// chorus-rogue: a participant that tries to write one chorus topic for a while, to test what
// DDS-Security lets through (params: --task's parameters, in --partition's task partition, default
// --task's). Prints one JSON line; exit 0 (writer created), 4 (writer
// refused), 5 (participant refused), 2 (bad arguments).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "chorus/dds/bus.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Options {
  std::string profiles;
  int domain = 0;
  std::string topic = "params";  // params | transitions | env_spec
  std::string task = "goal0";
  std::string partition;  // task whose partition the params writer uses (default: --task)
  std::size_t theta_size = 96;
  double seconds = 5.0;
};

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out + "\"";
}

/// Writes one sample per 50 ms for `seconds`; prints matched/written.
template <class Msg, class Make>
int flood(chorus::dds::Writer<Msg>& writer, double seconds, Make make) {
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  int matched_max = 0;
  std::uint64_t written = 0;
  for (std::uint32_t i = 1; Clock::now() < end; ++i) {
    matched_max = std::max(matched_max, writer.matched());
    if (writer.write(make(i))) ++written;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::printf("{\"participant\": true, \"writer\": true, \"matched_max\": %d, \"written\": %llu}\n", matched_max,
              static_cast<unsigned long long>(written));
  return 0;
}

int run(const Options& o) {
  chorus::dds::ParticipantConfig config;
  config.domain = o.domain;
  config.profiles_file = o.profiles;
  config.name = "chorus-rogue";
  std::unique_ptr<chorus::dds::Participant> participant;
  try {
    participant = std::make_unique<chorus::dds::Participant>(config);
  } catch (const std::exception& e) {
    std::printf("{\"participant\": false, \"error\": %s}\n", quoted(e.what()).c_str());
    return 5;
  }
  try {
    if (o.topic == "params") {
      auto writer = participant->params_writer(o.partition.empty() ? o.task : o.partition);
      // Bound to the actor as a learner would be (its EnvSpec, once seen), so that only what
      // DDS-Security lets through decides what the actor acts on.
      std::unique_ptr<chorus::dds::Reader<chorus::dds::EnvSpecMsg>> specs;
      try {
        specs = participant->env_spec_reader(nullptr);
      } catch (const std::exception&) {  // an identity that may not read it: unbound samples
      }
      chorus::dds::EnvSpecMsg spec;
      return flood(*writer, o.seconds, [&](std::uint32_t i) {
        chorus::dds::EnvSpecMsg seen;
        chorus::dds::SampleMeta meta;
        while (specs && specs->take(seen, &meta))
          if (meta.valid_data) spec = seen;
        chorus::dds::PolicyParamsMsg msg;
        msg.task = o.task;
        msg.actor_id = spec.actor_id;
        msg.epoch = spec.epoch;
        msg.version = 1000000 + i;
        msg.learner_id = 0xbad;
        msg.theta.assign(o.theta_size, 50.0);
        return msg;
      });
    }
    if (o.topic == "transitions") {
      auto writer = participant->transition_writer(chorus::dds::FlowMode::kRealtime);
      return flood(*writer, o.seconds, [&](std::uint32_t i) {
        chorus::TransitionBatch batch;
        batch.actor_id = 0xbad;
        batch.first_seq = i;
        return batch;
      });
    }
    if (o.topic == "env_spec") {
      auto writer = participant->env_spec_writer();
      return flood(*writer, o.seconds, [&](std::uint32_t) {
        chorus::dds::EnvSpecMsg spec;
        spec.actor_id = 0xbad;
        return spec;
      });
    }
  } catch (const std::exception& e) {
    std::printf("{\"participant\": true, \"writer\": false, \"error\": %s}\n", quoted(e.what()).c_str());
    return 4;
  }
  std::fprintf(stderr, "chorus-rogue: --topic '%s' (expected params, transitions or env_spec)\n", o.topic.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--profiles") o.profiles = value;
    else if (flag == "--domain") o.domain = std::atoi(value.c_str());
    else if (flag == "--topic") o.topic = value;
    else if (flag == "--task") o.task = value;
    else if (flag == "--partition") o.partition = value;
    else if (flag == "--theta-size") o.theta_size = std::strtoul(value.c_str(), nullptr, 10);
    else if (flag == "--seconds") o.seconds = std::atof(value.c_str());
    else {
      std::fprintf(stderr, "chorus-rogue: unknown flag '%s'\n", flag.c_str());
      return 2;
    }
  }
  if (o.profiles.empty() || argc % 2 == 0) {
    std::fprintf(stderr, "usage: chorus-rogue --profiles FILE [--domain N] [--topic params|transitions|env_spec] "
                         "[--task NAME] [--partition TASK] [--theta-size N] [--seconds S]\n");
    return 2;
  }
  return run(o);
}
