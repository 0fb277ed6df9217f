#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace chorus::dds {
class Participant;
}

namespace chorus::bench {

/// Where the distributed cases find their executables and put their logs, and how long
/// they measure.
struct ProcessBenchOptions {
  std::string bin_dir;         ///< directory of chorus-actor and chorus-learner
  std::string profiles;        ///< Fast DDS XML profiles file (default: the SHM + UDP profile)
  std::string work_dir;        ///< logs of the child processes (one subdirectory per run)
  int domain_base = 100;       ///< first DDS domain id; every run takes the next one
  double warmup_s = 1.0;       ///< seconds after the first step that are not measured
  double seconds = 3.0;        ///< length of the measured steady-state window
  double discovery_timeout_s = 30.0;  ///< deadline for every process to be matched and stepping
};

/// One transport measurement: actor + `learners` learner processes, lossless, fixed
/// behavior, against the in-process runner doing the same learning.
struct TransportResult {
  int learners = 0;
  std::uint32_t batch = 0;
  int domain = 0;
  bool data_sharing = false;                 ///< the processes ran with --data-sharing auto (else off)
  /// Bytes of Fast DDS data-sharing segments (/dev/shm/fast_datasharing_*) the first learner
  /// had mapped in the window: the actor's transition history when data sharing is in use.
  std::uint64_t learner_shared_bytes = 0;
  double transitions_per_s_per_learner = 0;  ///< the slowest learner, steady-state window
  double fastest_learner_transitions_per_s = 0;
  double actor_steps_per_s = 0;
  double inproc_transitions_per_s = 0;       ///< one process: actor stepping + N learners
  double ratio = 0;                          ///< distributed / in-process
  double actor_cpu_ns_per_transition = 0;    ///< actor utime+stime over the window / its steps
  double actor_cpu_fraction = 0;             ///< actor CPU seconds per wall second in the window
  double actor_blocked_fraction = 0;         ///< share of the window the actor spent inside write()
  double window_s = 0;
  double load_average = 0;                   ///< 1-minute load average at the start
  std::string error;                         ///< non-empty: the run failed (why); no figures then
  /// With a recorder (run_transport's `recorder_args`): its flags, the transitions/s it put on
  /// disk in the window, at its last status sample B/step on disk and the compression ratio,
  /// and the largest lag behind the actor's reported steps it reported.
  std::vector<std::string> recorder_args;
  double recorder_steps_per_s = 0;
  double recorder_bytes_per_step = 0;
  double recorder_compression_ratio = 0;
  std::uint64_t recorder_lag_steps = 0;
};

/// The argv of the benchmark's learner process `i` (task goal0..goal3 round robin; no
/// evaluation or publication inside a run; status every 0.2 s) on `domain`, then `extra`.
std::vector<std::string> bench_learner_argv(const ProcessBenchOptions& options, int i, int domain,
                                            const std::vector<std::string>& extra);

/// The benchmark's own participant ("chorus-bench") on `domain` with profiles file `profiles`,
/// in system `system` (empty: the unnamed system).
std::unique_ptr<dds::Participant> bench_participant(const std::string& profiles, int domain,
                                                    const std::string& system = "");

/// Steps per second of one process running a maze BehaviorActor (fixed behavior) and
/// `learners` Learners (tasks round robin), each validating and consuming every batch of
/// `batch` steps: the in-process equivalent of the distributed run. Measured over `seconds`
/// after `warmup_s`.
double inprocess_transitions_per_s(int learners, std::uint32_t batch, double warmup_s, double seconds);

/// Runs chorus-actor (--behavior fixed --flow lossless --batch `batch`) and `learners`
/// chorus-learner processes (tasks round robin; evaluation and publication at most once at
/// start and once at the end; all with --data-sharing auto when `data_sharing`, else off) on
/// domain `domain`, waits for discovery within the deadline, measures the steady-state window
/// from their status topics and /proc, then stops them. With `recorder_args` (not empty) a
/// chorus-record with those flags records the stream too, as one more lossless reader the actor
/// waits for. Throws std::runtime_error (with a
/// log tail) when a process fails or a deadline passes.
TransportResult run_transport(const ProcessBenchOptions& options, int learners, std::uint32_t batch, int domain,
                              bool data_sharing, const std::vector<std::string>& recorder_args = {});

/// Bytes of the Fast DDS data-sharing segments process `pid` has mapped (/proc/PID/maps lines
/// of /dev/shm/fast_datasharing_*); 0 when none or the process is gone.
std::uint64_t data_sharing_mapped_bytes(int pid);

}  // namespace chorus::bench
