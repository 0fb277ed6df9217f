// MCAP writer and reader: record layout, CRC, compression round trips, index offsets,
// truncated and corrupt files.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "chorus/environment.hpp"
#include "chorus/mcap.hpp"

using namespace chorus;
using namespace chorus::mcap;

namespace {

std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "chorus-unit-mcap";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

std::vector<unsigned char> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::vector<unsigned char>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                              static_cast<std::streamsize>(bytes.size()));
}

std::uint64_t u64_at(const std::vector<unsigned char>& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(b[at + i]) << (8 * i);
  return v;
}

/// Writes `count` messages of 100 bytes (message i filled with i % 251) alternately on two
/// channels, with small chunks so that the file has several.
/// `background`: WriterOptions::background; `flush_midway`: flush() after half of them.
void write_sample(const std::string& path, Compression compression, int count, bool background = false,
                  bool flush_midway = false) {
  WriterOptions options;
  options.compression = compression;
  options.chunk_size = 1000;
  options.background = background;
  Writer writer(path, options);
  const auto schema = writer.add_schema("chorus::wire::A", "omgidl", "struct A { long x; };");
  writer.add_channel(schema, "a", "cdr");
  writer.add_channel(schema, "b", "cdr", {{"k", "v"}});
  for (int i = 0; i < count; ++i) {
    std::vector<unsigned char> payload(100, static_cast<unsigned char>(i % 251));
    writer.write(static_cast<std::uint16_t>(i % 2), 1000 + static_cast<std::uint64_t>(i), 7, payload.data(),
                 payload.size());
    if (flush_midway && i == count / 2) writer.flush();  // a chunk closed early, as --flush-every does
  }
  writer.close();
}

}  // namespace

TEST_CASE("mcap writer's background thread writes the same bytes as the calling thread", "[mcap]") {
  for (Compression c : {Compression::kZstd, Compression::kLz4, Compression::kNone}) {
    const std::string inline_path = temp_path("inline.mcap"), background_path = temp_path("background.mcap");
    write_sample(inline_path, c, 500, false, true);
    write_sample(background_path, c, 500, true, true);
    const auto bytes = file_bytes(inline_path);
    CHECK(bytes.size() > 20000);  // several chunks: 500 messages of 100 bytes, chunks of 1000
    CHECK(file_bytes(background_path) == bytes);
    CHECK(read_file(background_path, [](const Channel&, const MessageView&) {}).messages == 500);
  }
}

TEST_CASE("mcap crc32 is the IEEE CRC-32 and continues across calls", "[mcap]") {
  const std::string text = "123456789";
  CHECK(crc32(text.data(), text.size()) == 0xCBF43926u);
  CHECK(crc32(text.data() + 4, 5, crc32(text.data(), 4)) == 0xCBF43926u);
  CHECK(crc32(text.data(), 0) == 0u);
}

TEST_CASE("mcap compression round trips with zstd, lz4 and none, and refuses garbage", "[mcap]") {
  std::vector<unsigned char> data(50000);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<unsigned char>((i * 7) % 13);
  for (Compression c : {Compression::kZstd, Compression::kLz4, Compression::kNone}) {
    const auto packed = compress(c, data.data(), data.size());
    if (c != Compression::kNone) CHECK(packed.size() < data.size() / 4);
    CHECK(decompress(c, packed.data(), packed.size(), data.size()) == data);
    CHECK_THROWS_AS(decompress(c, packed.data(), packed.size(), data.size() + 1), McapError);
  }
  std::vector<unsigned char> junk(64, 0x5A);
  CHECK_THROWS_AS(decompress(Compression::kZstd, junk.data(), junk.size(), 100), McapError);
  CHECK_THROWS_AS(decompress(Compression::kLz4, junk.data(), junk.size(), 100), McapError);
}

TEST_CASE("mcap compression names parse and bad ones are refused", "[mcap]") {
  CHECK(parse_compression("zstd") == Compression::kZstd);
  CHECK(parse_compression("lz4") == Compression::kLz4);
  CHECK(parse_compression("none") == Compression::kNone);
  CHECK_THROWS_WITH(parse_compression("gzip"), Catch::Contains("'gzip'") && Catch::Contains("zstd, lz4, none"));
  CHECK(std::string(spec_name(Compression::kNone)).empty());
  CHECK_THROWS_AS(from_spec_name("bz2"), McapError);
}

TEST_CASE("mcap file layout: magic, header, footer and summary offsets", "[mcap]") {
  const std::string path = temp_path("layout.mcap");
  write_sample(path, Compression::kNone, 40);
  const auto b = file_bytes(path);
  REQUIRE(b.size() > 100);
  CHECK(std::equal(kMagic, kMagic + 8, b.begin()));
  CHECK(std::equal(kMagic, kMagic + 8, b.end() - 8));
  CHECK(b[8] == kHeader);
  const std::size_t footer = b.size() - 8 - 29;
  CHECK(b[footer] == kFooter);
  CHECK(u64_at(b, footer + 1) == 20);
  const std::uint64_t summary_start = u64_at(b, footer + 9);
  const std::uint64_t offsets_start = u64_at(b, footer + 17);
  CHECK(b[summary_start - 13] == kDataEnd);  // data end: opcode, length 4, crc
  const std::uint32_t stored_crc = static_cast<std::uint32_t>(u64_at(b, footer + 25) & 0xFFFFFFFFu);
  CHECK(stored_crc == crc32(b.data() + summary_start, footer + 25 - summary_start));
  const Summary summary = read_summary(path);
  REQUIRE(summary.summary_offsets.size() == 4);
  for (const auto& [opcode, group] : summary.summary_offsets) {
    CHECK(group.first >= summary_start);
    CHECK(group.first + group.second <= offsets_start);
    CHECK(b[group.first] == opcode);
  }
  CHECK(summary.schemas.size() == 1);
  CHECK(summary.schemas[0].encoding == "omgidl");
  REQUIRE(summary.channels.size() == 2);
  CHECK(summary.channels[1].metadata.at("k") == "v");
  CHECK(summary.statistics.message_count == 40);
  CHECK(summary.statistics.channel_message_counts.at(0) == 20);
  CHECK(summary.statistics.message_start_time == 1000);
  CHECK(summary.statistics.message_end_time == 1039);
}

TEST_CASE("mcap chunk and message indexes point at their records", "[mcap]") {
  const std::string path = temp_path("index.mcap");
  write_sample(path, Compression::kZstd, 100);
  const auto b = file_bytes(path);
  const Summary summary = read_summary(path);
  REQUIRE(summary.chunk_indexes.size() >= 5);
  CHECK(summary.statistics.chunk_count == summary.chunk_indexes.size());
  for (const ChunkIndex& index : summary.chunk_indexes) {
    CHECK(b[index.chunk_start_offset] == kChunk);
    CHECK(u64_at(b, index.chunk_start_offset + 1) + 9 == index.chunk_length);
    CHECK(index.compression == "zstd");
    const std::size_t records_at = index.chunk_start_offset + 9 + 8 + 8 + 8 + 4 + 4 + 4 + 8;
    const auto plain = decompress(Compression::kZstd, b.data() + records_at, index.compressed_size,
                                  index.uncompressed_size);
    std::uint64_t index_bytes = 0;
    for (const auto& [channel, offset] : index.message_index_offsets) {
      CHECK(b[offset] == kMessageIndex);
      const std::uint64_t length = u64_at(b, offset + 1);
      index_bytes += 9 + length;
      const std::uint64_t first_message = u64_at(b, offset + 9 + 2 + 4 + 8);
      CHECK(plain[first_message] == kMessage);
      CHECK(plain[first_message + 9] == channel);
    }
    CHECK(index_bytes == index.message_index_length);
    CHECK(index.message_index_offsets.begin()->second == index.chunk_start_offset + index.chunk_length);
  }
}

TEST_CASE("mcap reader returns every message in order and checks the summary", "[mcap]") {
  for (Compression c : {Compression::kZstd, Compression::kLz4, Compression::kNone}) {
    const std::string path = temp_path(std::string("roundtrip-") + (spec_name(c)[0] ? spec_name(c) : "none") + ".mcap");
    write_sample(path, c, 101);
    std::vector<std::uint64_t> times;
    std::vector<std::uint32_t> sequences;
    const ReadResult r = read_file(path, [&](const Channel& ch, const MessageView& m) {
      CHECK(ch.topic == (m.channel_id == 0 ? "a" : "b"));
      REQUIRE(m.size == 100);
      CHECK(m.data[0] == static_cast<unsigned char>((m.log_time - 1000) % 251));
      times.push_back(m.log_time);
      sequences.push_back(m.sequence);
    });
    CHECK(r.complete);
    CHECK_FALSE(r.truncated);
    CHECK(r.messages == 101);
    CHECK(r.messages_per_channel.at(0) == 51);
    REQUIRE(times.size() == 101);
    for (std::size_t i = 0; i < times.size(); ++i) CHECK(times[i] == 1000 + i);
    CHECK(sequences[100] == 50);
  }
}

TEST_CASE("mcap reader stops after the chunk at whose end done() holds", "[mcap]") {
  const std::string path = temp_path("early-stop.mcap");
  write_sample(path, Compression::kZstd, 100);
  const std::size_t chunks = read_summary(path).chunk_indexes.size();
  REQUIRE(chunks >= 3);
  std::uint64_t delivered = 0;
  const ReadResult r = read_file(
      path, [&](const Channel&, const MessageView&) { ++delivered; }, [&] { return delivered > 0; });
  CHECK(r.chunks == 1);
  CHECK(delivered == r.messages);
  CHECK(delivered < 100);
  CHECK_FALSE(r.complete);
  CHECK_FALSE(r.truncated);
  // control: without done() the whole file is read
  CHECK(read_file(path, [](const Channel&, const MessageView&) {}).chunks == chunks);
}

TEST_CASE("mcap read_chunk reads one chunk found by time through the chunk index", "[mcap]") {
  const std::string path = temp_path("seek.mcap");
  write_sample(path, Compression::kLz4, 100);
  const Summary summary = read_summary(path);
  const std::uint64_t wanted = 1050;
  int read = 0;
  for (const ChunkIndex& index : summary.chunk_indexes) {
    if (index.message_start_time > wanted || index.message_end_time < wanted) continue;
    bool found = false;
    read_chunk(path, summary, index, [&](const Channel&, const MessageView& m) { found |= m.log_time == wanted; });
    CHECK(found);
    ++read;
  }
  CHECK(read == 1);
}

TEST_CASE("mcap reader reports a truncated file up to its last complete chunk", "[mcap]") {
  const std::string path = temp_path("full.mcap");
  write_sample(path, Compression::kZstd, 100);
  const auto b = file_bytes(path);
  const Summary summary = read_summary(path);
  const ChunkIndex& third = summary.chunk_indexes.at(2);
  const std::string cut = temp_path("cut.mcap");
  for (std::uint64_t cut_at : {third.chunk_start_offset + 20, third.chunk_start_offset + 4, third.chunk_start_offset}) {
    write_bytes(cut, std::vector<unsigned char>(b.begin(), b.begin() + static_cast<long>(cut_at)));
    std::uint64_t delivered = 0;
    const ReadResult r = read_file(cut, [&](const Channel&, const MessageView&) { ++delivered; });
    CHECK(r.truncated);
    CHECK_FALSE(r.complete);
    CHECK(r.chunks == 2);
    CHECK(r.valid_bytes == third.chunk_start_offset);
    CHECK(delivered == r.messages);
    CHECK(r.messages > 0);
    CHECK_THAT(r.truncation, Catch::Contains(cut) && Catch::Contains(std::to_string(third.chunk_start_offset)));
  }
}

TEST_CASE("mcap reader names the file and offset of a corrupt chunk and delivers nothing of it", "[mcap]") {
  const std::string path = temp_path("corrupt-src.mcap");
  write_sample(path, Compression::kNone, 100);
  auto b = file_bytes(path);
  const Summary summary = read_summary(path);
  const ChunkIndex& second = summary.chunk_indexes.at(1);
  b[second.chunk_start_offset + second.chunk_length - 3] ^= 0xFF;  // a payload byte
  const std::string bad = temp_path("corrupt.mcap");
  write_bytes(bad, b);
  std::uint64_t delivered = 0;
  const auto first_chunk_messages = summary.chunk_indexes.at(0).message_index_offsets.size();
  CHECK_THROWS_WITH(read_file(bad, [&](const Channel&, const MessageView&) { ++delivered; }),
                    Catch::Contains(bad) && Catch::Contains("offset " + std::to_string(second.chunk_start_offset)) &&
                        Catch::Contains("CRC mismatch"));
  std::uint64_t in_first = 0;
  read_chunk(path, summary, summary.chunk_indexes.at(0), [&](const Channel&, const MessageView&) { ++in_first; });
  CHECK(delivered == in_first);
  CHECK(first_chunk_messages == 2);
}

TEST_CASE("mcap reader refuses a file that is not MCAP", "[mcap]") {
  const std::string path = temp_path("not.mcap");
  write_bytes(path, std::vector<unsigned char>(100, 'x'));
  CHECK_THROWS_WITH(read_file(path, [](const Channel&, const MessageView&) {}), Catch::Contains("not an MCAP file"));
  CHECK_THROWS_AS(read_summary(path), McapError);
}
