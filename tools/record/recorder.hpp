#pragma once
// chorus-record's service: subscribes to the actor's streams with raw type support and writes
// every sample, as sent, to MCAP files (recording.hpp).
#include <atomic>
#include <cstdint>
#include <string>

namespace chorus::record {

/// What chorus-record was asked to do (its flags).
struct RecorderConfig {
  int domain = 0;
  std::string profiles;            ///< Fast DDS XML profiles file
  std::string system;              ///< --system: the system whose topics are recorded; empty: unnamed
  std::string out;                 ///< output directory
  std::string compression = "zstd";
  double split_size_mb = 0;        ///< 0: no split by size
  double split_seconds = 0;        ///< 0: no split by duration
  std::uint32_t chunk_kb = 4096;   ///< uncompressed chunk size
  bool until_end = false;          ///< exit 0 once the actor's EndOfStream and every step before it are on disk
  double wait_timeout = 0;         ///< seconds to wait for an actor's EnvSpec (0: forever; else exit 3)
  double status_period = 1.0;      ///< seconds between status lines on stderr
  double flush_seconds = 1.0;      ///< a chunk is closed at least this often (bounds a kill -9's loss)
  double end_grace = 2.0;          ///< realtime + --until-end: seconds without data after the end of stream

  /// Throws InputError naming the first flag out of range (value and accepted range).
  void validate() const;
};

/// Records until stopped (or the end of stream with until_end). Exit codes: 0 done, 1 a
/// write failed (disk full: the message names the file and offset), 3 no actor in time.
class Recorder {
 public:
  explicit Recorder(RecorderConfig config);
  /// Runs the recording loop; returns the exit code.
  int Run();
  /// Asks Run() to finish the files and return (signal-safe: sets a flag).
  void Stop() { stop_.store(true); }

 private:
  RecorderConfig config_;
  std::atomic<bool> stop_{false};
};

}  // namespace chorus::record
