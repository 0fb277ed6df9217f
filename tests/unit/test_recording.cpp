// chorus-record's DDS-free parts against the generated CDR encoding: the batch and
// end-of-stream peeks, the stream tracker, and a recording sink split into files.
#include <catch2/catch.hpp>

#include <filesystem>

#include "chorus/dds/wire_codec.hpp"
#include "recording.hpp"

using namespace chorus;

namespace {

TransitionBatch sample_batch(std::uint64_t first_seq, std::size_t steps, std::uint32_t observation_dim) {
  TransitionBatch b;
  b.actor_id = 0x1122334455667788ULL;
  b.epoch = 77;
  b.first_seq = first_seq;
  b.observation_dim = observation_dim;
  b.action_dim = 1;
  b.num_rewards = 2;
  for (std::size_t i = 0; i < steps; ++i) {
    for (std::uint32_t k = 0; k < observation_dim; ++k) b.observations.push_back(static_cast<double>(i + k));
    b.actions.push_back(1.0);
    b.behavior_prob.push_back(0.25);
    b.behavior_policy.push_back(-1);
    b.param_version.push_back(3);
    b.rewards.push_back(0.0);
    b.rewards.push_back(1.0);
  }
  return b;
}

}  // namespace

TEST_CASE("record peek_batch reads the header of a TransitionBatch as fastddsgen encodes it", "[record]") {
  for (std::uint32_t dim : {1u, 3u}) {
    const dds::CdrBytes bytes = dds::encode(sample_batch(123456789, 256, dim));
    const auto header = record::peek_batch(bytes.data(), bytes.size());
    REQUIRE(header);
    CHECK(header->actor_id == 0x1122334455667788ULL);
    CHECK(header->epoch == 77);
    CHECK(header->first_seq == 123456789);
    CHECK(header->steps == 256);
  }
  const dds::CdrBytes bytes = dds::encode(sample_batch(0, 4, 1));
  CHECK_FALSE(record::peek_batch(bytes.data(), 20));
  const unsigned char not_cdr[8] = {7, 7, 0, 0, 0, 0, 0, 0};
  CHECK_FALSE(record::peek_batch(not_cdr, sizeof not_cdr));
}

TEST_CASE("record peek_end_of_stream reads an encoded EndOfStream", "[record]") {
  dds::EndOfStreamMsg end;
  end.actor_id = 42;
  end.epoch = 9;
  end.total_steps = 200000;
  const dds::CdrBytes bytes = dds::encode(end);
  const auto fields = record::peek_end_of_stream(bytes.data(), bytes.size());
  REQUIRE(fields);
  CHECK(fields->actor_id == 42);
  CHECK(fields->epoch == 9);
  CHECK(fields->total_steps == 200000);
}

TEST_CASE("record stream tracker counts steps and gaps and knows when the end is on disk", "[record]") {
  record::StreamTracker tracker;
  tracker.on_batch({1, 5, 0, 100});
  tracker.on_batch({1, 5, 100, 100});
  tracker.on_batch({2, 1, 200, 100});  // another actor: ignored
  tracker.on_batch({1, 5, 300, 100});  // steps 200..299 missed
  CHECK(tracker.steps() == 300);
  CHECK(tracker.gaps() == 1);
  CHECK(tracker.steps_missed() == 100);
  tracker.on_end({1, 5, 500});
  CHECK(tracker.ended());
  CHECK_FALSE(tracker.complete());
  tracker.on_batch({1, 5, 400, 100});
  CHECK(tracker.complete());
}

TEST_CASE("record sink splits by size and repeats the latched EnvSpec in every file", "[record]") {
  const auto dir = std::filesystem::temp_directory_path() / "chorus-unit-recording";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  record::SinkOptions options;
  options.dir = dir.string();
  options.writer.chunk_size = 64 * 1024;
  options.writer.compression = mcap::Compression::kNone;
  options.split_bytes = 1000 * 1000;
  std::vector<record::TopicSpec> topics = {{"chorus/env_spec", "chorus::wire::EnvSpec", true},
                                           {"chorus/transitions", "chorus::wire::TransitionBatch", false}};
  record::RecordingSink sink(options, topics);
  const dds::CdrBytes spec = {0, 1, 0, 0, 9, 9, 9, 9};
  sink.write(0, 1, 1, spec);
  for (std::uint64_t i = 0; i < 200; ++i) {
    const dds::CdrBytes batch = dds::encode(sample_batch(i * 256, 256, 1));
    sink.write(1, 2 + i, 2 + i, batch);
  }
  sink.close();
  REQUIRE(sink.files().size() >= 3);
  std::uint64_t batches = 0;
  for (const std::string& file : sink.files()) {
    std::uint64_t specs = 0;
    const auto result = mcap::read_file(file, [&](const mcap::Channel& c, const mcap::MessageView&) {
      specs += c.topic == "chorus/env_spec";
      batches += c.topic == "chorus/transitions";
    });
    CHECK(result.complete);
    CHECK(specs == 1);
    CHECK(result.schemas.size() == 2);
    CHECK(result.schemas[0].data == record::wire_idl_text());
  }
  CHECK(batches == 200);
  CHECK(record::wire_idl_text().find("struct TransitionBatch") != std::string::npos);
}
