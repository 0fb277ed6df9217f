#pragma once
// MCAP files (https://mcap.dev/spec, major version 0): a writer with chunk compression (zstd,
// lz4 or none), message indexes, chunk indexes, a summary section with summary offsets and
// CRCs; and a reader that verifies CRCs, decompresses chunks, iterates messages in file order,
// and reports a truncated file up to its last complete chunk. No DDS here: messages are bytes.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace chorus::mcap {

/// A malformed, corrupt or unwritable MCAP file; the message names the file and, when it is
/// about one record, its byte offset.
class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Chunk compression.
enum class Compression { kNone, kZstd, kLz4 };
/// Parses "zstd" | "lz4" | "none"; throws chorus::InputError naming the value otherwise.
Compression parse_compression(const std::string& text);
/// The name the spec writes into a chunk record: "zstd", "lz4" or "" (none).
const char* spec_name(Compression compression);
/// Compression whose spec name is `name`; throws McapError for an unsupported one.
Compression from_spec_name(const std::string& name);

/// Record opcodes of the spec.
enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// The 8 magic bytes that begin and end every MCAP file.
extern const unsigned char kMagic[8];

/// CRC-32 (IEEE 802.3, zlib's) of `size` bytes, continuing from `crc` (0 to start).
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

/// `size` bytes compressed with `compression` (zstd or lz4 frame; kNone copies).
std::vector<unsigned char> compress(Compression compression, const unsigned char* data, std::size_t size,
                                    int zstd_level = 1);
/// compress() into `buffer` (grown when too small, never shrunk: reused, nothing allocated once
/// warm); returns the compressed size (the bytes [0, size) of `buffer`).
std::size_t compress_into(Compression compression, const unsigned char* data, std::size_t size, int zstd_level,
                          std::vector<unsigned char>& buffer);
/// Inverse of compress(); throws McapError when the bytes do not decompress to exactly
/// `uncompressed_size` bytes.
std::vector<unsigned char> decompress(Compression compression, const unsigned char* data, std::size_t size,
                                      std::size_t uncompressed_size);
/// decompress() into `buffer` (grown when too small, never shrunk: reused; one decompression
/// context per thread); returns where the `uncompressed_size` plain bytes are: `buffer`'s
/// start, or `data` itself for kNone (nothing copied).
const unsigned char* decompress_into(Compression compression, const unsigned char* data, std::size_t size,
                                     std::size_t uncompressed_size, std::vector<unsigned char>& buffer);

/// A schema record.
struct Schema {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;  ///< e.g. "omgidl"
  std::string data;      ///< the schema text
};

/// A channel record.
struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  ///< e.g. "cdr"
  std::map<std::string, std::string> metadata;
};

/// One message as the reader hands it out; `data` points into the reader's chunk buffer and
/// is valid only during the callback.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;      ///< ns since the Unix epoch (the recorder: when it received)
  std::uint64_t publish_time = 0;  ///< ns since the Unix epoch (the recorder: the writer's time)
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::uint64_t chunk_offset = 0;  ///< file offset of the chunk record that holds it
};

/// A chunk index record (summary section).
struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;  ///< whole record: opcode, length and content
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

/// The statistics record.
struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

/// How the writer lays out a file.
struct WriterOptions {
  Compression compression = Compression::kZstd;
  std::size_t chunk_size = 4u << 20;  ///< uncompressed bytes after which a chunk is closed
  int zstd_level = 1;                 ///< zstd compression level (1 = fastest)
  /// Compress, CRC and write closed chunks on a thread of the writer's own, so that the caller
  /// (chorus-record's DDS loop) goes on appending messages meanwhile; at most two closed
  /// chunks wait for it (then write() waits). false: in the calling thread.
  bool background = false;
  std::string profile;                ///< header profile ("" = none)
  std::string library = "chorus";     ///< header library
};

/// Writes one MCAP file. Schemas and channels go to the data section as they are added (so a
/// truncated file still describes its messages) and again to the summary. Every closed chunk
/// is followed by its message indexes and handed to the OS at once (fflush), so after a kill -9
/// the file holds every complete chunk. close() writes the data end, summary, summary offsets
/// and footer, and fsyncs. With WriterOptions::background a write failure of a closed chunk
/// is thrown by the next write(), flush() or close().
class Writer {
 public:
  /// Creates `path` (truncating it) and writes the magic and the header; throws McapError.
  Writer(const std::string& path, const WriterOptions& options);
  /// Closes the file if close() was not called (errors are swallowed there: call close()).
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Adds a schema; returns its id (1, 2, ...).
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  /// Adds a channel of schema `schema_id`; returns its id (0, 1, ...).
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// Appends a message to the open chunk (sequence: a per-channel counter from 0); closes the
  /// chunk once it holds options.chunk_size bytes. Throws McapError on a write failure.
  void write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time, const void* data,
             std::size_t size);
  /// Closes the open chunk (if any) and hands the file to the OS.
  void flush();
  /// Finishes the file (see the class comment); idempotent. Throws McapError.
  void close();

  /// Bytes in the file so far (closed chunks and records; not the open chunk, nor closed
  /// chunks still waiting for the background thread).
  std::uint64_t bytes_written() const { return file_offset_.load(); }
  /// Uncompressed bytes of the open chunk.
  std::size_t open_chunk_bytes() const { return open_.records.size(); }
  /// Messages written so far (open chunk included).
  std::uint64_t message_count() const { return statistics_.message_count; }
  /// Sum of the chunk records' uncompressed sizes so far (closed chunks).
  std::uint64_t uncompressed_chunk_bytes() const { return uncompressed_total_; }
  /// Sum of their compressed sizes.
  std::uint64_t compressed_chunk_bytes() const { return compressed_total_; }
  /// The file's path.
  const std::string& path() const { return path_; }

 private:
  /// A closed chunk: its uncompressed records, message indexes and time range.
  struct ClosedChunk {
    std::vector<unsigned char> records;
    std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> message_index;
    std::uint64_t start_time = 0, end_time = 0;
  };
  void put(const void* data, std::size_t size);
  void put(const std::vector<unsigned char>& bytes) { put(bytes.data(), bytes.size()); }
  void close_chunk();
  void write_chunk(ClosedChunk& chunk);
  void background_loop();
  void drain();
  void stop_background();
  void write_summary();

  std::string path_;
  WriterOptions options_;
  std::FILE* file_ = nullptr;
  std::atomic<std::uint64_t> file_offset_{0};
  std::uint32_t data_crc_ = 0;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<std::uint32_t> next_sequence_;
  ClosedChunk open_;                       ///< the open chunk
  std::vector<unsigned char> compressed_;  ///< compression output, reused (the writing thread's)
  std::vector<ChunkIndex> chunk_indexes_;
  Statistics statistics_;
  std::atomic<std::uint64_t> uncompressed_total_{0};
  std::atomic<std::uint64_t> compressed_total_{0};
  bool closed_ = false;
  // WriterOptions::background: closed chunks queued for background_loop(), spare buffers.
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<ClosedChunk> queue_;
  std::vector<std::vector<unsigned char>> spare_;
  bool busy_ = false, stopping_ = false;
  std::exception_ptr error_;
};

/// The summary section of a finished file, as read through its footer.
struct Summary {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  Statistics statistics;
  std::vector<ChunkIndex> chunk_indexes;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> summary_offsets;  ///< opcode -> (start, length)
};

/// What a linear read of a file found.
struct ReadResult {
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::map<std::uint16_t, std::uint64_t> messages_per_channel;
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  bool complete = false;         ///< the data end, summary and footer were there and checked
  bool truncated = false;        ///< the file ends inside the data section
  std::uint64_t valid_bytes = 0;  ///< truncated: offset just past the last complete chunk / record
  std::string truncation;        ///< truncated: "FILE: truncated at offset N (...); read up to M"
};

/// Called for each message, in file order, with its channel.
using MessageCallback = std::function<void(const Channel& channel, const MessageView& message)>;

/// Reads the whole file in order: verifies the magic, each chunk's uncompressed CRC, the data
/// section CRC and, when the file is complete, the summary CRC and that the summary's chunk
/// indexes and statistics agree with what was read. A file that ends early (a recorder killed
/// with -9) is read up to its last complete chunk and reported in ReadResult::truncated. A
/// corrupt record (CRC mismatch, bad length, a chunk that does not decompress) throws
/// McapError naming the file and the record's offset; no message of that chunk is delivered.
/// With `done`: stops after the first chunk at whose end done() is true (neither complete nor
/// truncated then; the rest of the file is neither read nor checked).
ReadResult read_file(const std::string& path, const MessageCallback& on_message,
                     const std::function<bool()>& done = {});

/// Reads the summary section of a finished file through its footer and verifies the summary
/// CRC; throws McapError for a file without a (valid) summary.
Summary read_summary(const std::string& path);

/// Reads one chunk record at `chunk_start_offset` (from a ChunkIndex: seeking by time), checks
/// its CRC and calls `on_message` for each message in it. Throws McapError.
void read_chunk(const std::string& path, const Summary& summary, const ChunkIndex& index,
                const MessageCallback& on_message);

}  // namespace chorus::mcap
