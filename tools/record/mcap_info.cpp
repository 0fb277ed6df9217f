// chorus-mcap-info: reads MCAP recordings with chorus's reader (CRCs, summary, truncation) and
// prints one JSON line per file: counts per topic, chunks, the transition steps and sequence
// range, and what was wrong. Exit 0 when every file was read (a truncated file is readable up
// to its last complete chunk), 1 when a file is corrupt or not MCAP, 2 for bad arguments.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <iostream>

#include "chorus/cli_options.hpp"
#include "chorus/mcap.hpp"
#include "recording.hpp"

namespace {

nlohmann::json describe(const std::string& path) {
  nlohmann::json out = {{"file", path}};
  std::map<std::string, std::uint64_t> per_topic;
  chorus::record::StreamTracker tracker;
  std::uint64_t first_seq = 0;
  bool any_batch = false;
  const auto result = chorus::mcap::read_file(path, [&](const chorus::mcap::Channel& channel,
                                                        const chorus::mcap::MessageView& m) {
    ++per_topic[channel.topic];
    if (channel.topic == "chorus/transitions") {
      if (auto h = chorus::record::peek_batch(m.data, m.size)) {
        if (!any_batch) first_seq = h->first_seq;
        any_batch = true;
        tracker.on_batch(*h);
      }
    } else if (channel.topic == "chorus/end_of_stream") {
      if (auto e = chorus::record::peek_end_of_stream(m.data, m.size)) tracker.on_end(*e);
    }
  });
  out["complete"] = result.complete;
  out["truncated"] = result.truncated;
  if (result.truncated) out["truncation"] = result.truncation;
  out["valid_bytes"] = result.valid_bytes;
  out["messages"] = result.messages;
  out["chunks"] = result.chunks;
  out["topics"] = per_topic;
  out["steps"] = tracker.steps();
  out["first_seq"] = first_seq;
  out["next_seq"] = tracker.next_seq();
  out["gaps"] = tracker.gaps();
  out["end_of_stream_total_steps"] = tracker.ended() ? nlohmann::json(tracker.total_steps()) : nlohmann::json();
  nlohmann::json schemas = nlohmann::json::array();
  for (const auto& s : result.schemas) schemas.push_back({{"name", s.name}, {"encoding", s.encoding}});
  out["schemas"] = schemas;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> files;
  CLI::App app{"Reads chorus MCAP recordings and prints what they hold, one JSON line per file.", "chorus-mcap-info"};
  app.add_option("files", files, "MCAP files")->required()->check(CLI::ExistingFile);
  return chorus::run_cli(app, argc, argv, [&] {
    int code = 0;
    for (const std::string& file : files) {
      try {
        std::cout << describe(file).dump() << std::endl;
      } catch (const chorus::mcap::McapError& e) {
        std::cout << nlohmann::json{{"file", file}, {"error", e.what()}}.dump() << std::endl;
        std::cerr << "chorus-mcap-info: error: " << e.what() << '\n';
        code = 1;
      }
    }
    return code;
  });
}
