#pragma once
// chorus-record's service: subscribes to the actor's streams with raw type support and writes
// every sample, as sent, to MCAP files (recording.hpp).
#include <atomic>
#include <cstdint>
#include <string>

#include "chorus/cli_options.hpp"
#include "chorus/config_fields.hpp"
#include "chorus/dds/bus.hpp"

namespace chorus::record {

/// What chorus-record was asked to do (its flags).
struct RecorderConfig {
  DdsFlags dds;                    ///< --domain, --profiles, --status-period, --system (of the recorded system)
  std::string out;                 ///< output directory
  std::string compression = "zstd";
  double split_size_mb = 0;        ///< 0: no split by size
  double split_seconds = 0;        ///< 0: no split by duration
  std::uint32_t chunk_kb = 4096;   ///< uncompressed chunk size
  int zstd_level = 1;              ///< zstd compression level (negative: zstd's fast levels)
  bool inline_writes = false;      ///< compress and write chunks in the DDS loop's thread (no writer thread)
  bool until_end = false;          ///< exit 0 once the actor's EndOfStream and every step before it are on disk
  double wait_timeout = 0;         ///< seconds to wait for an actor's EnvSpec (0: forever; else exit 3)
  double flush_seconds = 1.0;      ///< a chunk is closed at least this often (bounds a kill -9's loss)
  double end_grace = 2.0;          ///< realtime + --until-end: seconds without data after the end of stream

  /// Throws InputError naming the first flag out of range (value and accepted range).
  void validate() const;

  /// The fields, once (flags and ranges derive from it): visit(Field, value&) each. The
  /// split sizes also take 0 (no split), checked in validate().
  template <class Self, class Visit>
  static void each_field(Self& c, Visit&& visit) {
    DdsFlags::each_link_field(c.dds, visit);
    visit(Field("--out", "directory of the MCAP files (created)").no_default().needed(), c.out);
    visit(Field("--compression", "chunk compression: zstd | lz4 | none"), c.compression);
    visit(Field("--split-size", "start a new file past this many MB (0: never)"), c.split_size_mb);
    visit(Field("--split-seconds", "start a new file after this many seconds (0: never)"), c.split_seconds);
    visit(Field("--chunk-size", "uncompressed chunk size in KB").in(1, 1 << 20, RangeEnds::kClosed, "KB"),
          c.chunk_kb);
    visit(Field("--zstd-level", "zstd compression level (1 fastest of the normal levels; negative: faster)")
              .in(-7, 19, RangeEnds::kClosed, ""),
          c.zstd_level);
    visit(Field("--inline-writes", "compress and write chunks in the thread that takes the samples (default: a "
                                   "writer thread of its own)")
              .no_default(),
          c.inline_writes);
    visit(Field("--until-end", "exit 0 once the actor's EndOfStream and every transition before it are on disk")
              .no_default(),
          c.until_end);
    visit(Field("--wait-timeout", "seconds to wait for an actor, exit 3 after (0: forever)").at_least(0),
          c.wait_timeout);
    visit(Field("--flush-every", "close the open chunk at least every S seconds")
              .in(0, 3600, RangeEnds::kOpenLow, "seconds"),
          c.flush_seconds);
    visit(Field("--end-grace", "realtime + --until-end: seconds without data after the end")
              .in(0, 3600, RangeEnds::kOpenLow, "seconds"),
          c.end_grace);
  }
};

/// Records until stopped (or the end of stream with until_end). Exit codes: 0 done, 1 a
/// write failed (disk full: the message names the file and offset), 3 no actor in time.
class Recorder {
 public:
  explicit Recorder(RecorderConfig config);
  /// Runs the recording loop; returns the exit code.
  int Run();
  /// Asks Run() to finish the files and return, and wakes its loop (not async-signal-safe:
  /// run_until_signalled calls it from its signal-watcher thread).
  void Stop() {
    stop_.store(true);
    notifier_.notify();
  }

 private:
  RecorderConfig config_;
  std::atomic<bool> stop_{false};
  dds::Notifier notifier_;  ///< wakes the loop: samples, matches, Stop()
};

}  // namespace chorus::record
