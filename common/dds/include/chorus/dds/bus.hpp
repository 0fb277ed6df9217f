#pragma once
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "chorus/dds/messages.hpp"
#include "chorus/transition.hpp"

namespace chorus::dds {

/// Thrown when the middleware refuses something at setup (profiles file, participant, endpoint).
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Flow mode of the transition stream (docs/design.md §3).
enum class FlowMode {
  kLossless,  ///< reliable; the actor waits for the slowest matched learner
  kRealtime,  ///< best effort; the actor never blocks, slow learners see gaps
};
/// Parses "lossless" | "realtime"; throws InputError otherwise.
FlowMode parse_flow_mode(const std::string& text);
/// Inverse of parse_flow_mode.
const char* to_string(FlowMode mode);

/// Largest domain id whose RTPS ports stay below 65536 with the default port mapping.
constexpr int kMaxDomainId = 232;
/// Largest OWNERSHIP_STRENGTH a learner's parameters may have (--ownership-strength).
constexpr std::int32_t kMaxOwnershipStrength = 2147483647;

/// Topic names of the wire contract.
namespace topics {
constexpr const char* kEnvSpec = "chorus/env_spec";
constexpr const char* kTransitions = "chorus/transitions";
constexpr const char* kEndOfStream = "chorus/end_of_stream";
constexpr const char* kParams = "chorus/params";
constexpr const char* kLearnerStatus = "chorus/learner_status";
constexpr const char* kActorStatus = "chorus/actor_status";
constexpr const char* kRecorderStatus = "chorus/recorder_status";
}  // namespace topics

/// DDS partitions: the one place that names them. The learner of task T publishes chorus/params
/// and chorus/learner_status in partition task_partition(T) only, so that DDS-Security
/// permissions can grant a learner identity the parameters of its own task
/// (deploy/security/make-identities). Every other topic uses system_partition(): the default
/// partition for the unnamed system, so unrelated systems (--system) on one domain never match.
///
///   unnamed system:  ""                 chorus.task.T                chorus.task.*
///   system S:        chorus.system.S    chorus.system.S.task.T       chorus.system.S.task.*
namespace partitions {
constexpr const char* kTaskPrefix = "chorus.task.";      ///< task_partition(T) = kTaskPrefix + T
constexpr const char* kAllTasks = "chorus.task.*";       ///< wildcard: every task's partition
constexpr const char* kSystemPrefix = "chorus.system.";  ///< system_partition(S) = kSystemPrefix + S
/// Participant property (propagated through discovery) naming the system; absent when unnamed.
constexpr const char* kSystemProperty = "chorus.system";
}  // namespace partitions

/// True when `name` (a task or a system) may be put into a partition name: 1 to 64 letters,
/// digits, '_' or '-' (no '.', and none of the partition wildcard characters * ? [ ] \).
bool is_partition_safe(const std::string& name);
/// Throws InputError naming `system` unless it is empty (the unnamed system) or partition-safe.
void check_system_name(const std::string& system);
/// The partition of the system-wide topics of `system`: "" (default) when unnamed.
std::string system_partition(const std::string& system);
/// The partition of task `task` of `system`; throws InputError naming the task or the system
/// when it is not partition-safe.
std::string task_partition(const std::string& task, const std::string& system = "");
/// The wildcard partition of every task of `system`.
std::string all_tasks_partition(const std::string& system = "");

/// Where and how to join the DDS domain.
struct ParticipantConfig {
  int domain = 0;             ///< DDS domain id, [0, kMaxDomainId]
  std::string profiles_file;  ///< Fast DDS XML profiles (deploy/qos/)
  std::string participant_profile = "chorus.participant";
  std::string name = "chorus";  ///< participant name (seen by tools)
  std::string system;           ///< --system: the system's own partitions; empty: the unnamed system
  /// The transition endpoints may use Fast DDS data sharing when the batches fit the bounded
  /// type (fits_bounded_transitions); false: always the unbounded type over the transports.
  /// Off by default: no throughput gain measured on 2 cores, and a lossless writer with 8
  /// data-sharing learners stalled (docs/performance.md, "Data sharing").
  bool data_sharing = false;
};

/// Elements each sequence of the bounded (data-sharing) TransitionBatch type holds.
std::size_t transition_sequence_bound();
/// True when every batch of the actor announcing `spec` fits the bounded TransitionBatch type:
/// batch_size steps times the widest per-step field (observation, action, rewards, raw signals) is at most
/// transition_sequence_bound().
bool fits_bounded_transitions(const EnvSpecMsg& spec);

/// Path of the default profiles file (kDefaultProfilesFile in the data directory,
/// chorus/data_dir.hpp), or "" when no candidate holds it (check_profiles_file then names them).
std::string default_profiles_file();

/// The Fast DDS version of the headers this layer was compiled with (FASTRTPS_VERSION_STR).
std::string fastdds_version();

/// The shared endpoint profiles a transport profiles file goes with: chorus-endpoints.xml
/// beside `profiles_file` when it is there, else the one beside default_profiles_file().
std::string endpoint_profiles_file(const std::string& profiles_file);

/// Loads endpoint_profiles_file(profiles_file), then `profiles_file` (its transport and
/// participant profiles) into Fast DDS; throws DdsError naming the file that failed.
void load_profiles(const std::string& profiles_file);

/// Wakes a waiting thread when data arrives or a match changes on any reader attached to it.
class Notifier {
 public:
  /// Marks an event and wakes the waiter.
  void notify() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      pending_ = true;
    }
    cv_.notify_all();
  }
  /// Waits until an event happened since the previous wait or `timeout` passed; true on event.
  bool wait_for(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    const bool woke = cv_.wait_for(lock, timeout, [this] { return pending_; });
    pending_ = false;
    return woke;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool pending_ = false;
};

/// What came with a sample beside its data.
struct SampleMeta {
  std::uint64_t publisher = 0;  ///< hash of the publishing writer's handle
  bool valid_data = true;       ///< false: an instance state change (disposed / no writers)
  bool alive = true;            ///< instance state ALIVE
  /// Readers of given task partitions: the task whose partition the sample came through
  /// (compare it with the task inside the sample); null for the wildcard or no partition.
  const std::string* partition_task = nullptr;
  /// When the writer wrote it: nanoseconds since the epoch of the writer's system clock
  /// (comparable with std::chrono::system_clock on the same host).
  std::int64_t source_time_ns = 0;
};

class Participant;

/// Typed writer of one topic; `Msg` is one of the core twins in messages.hpp or TransitionBatch.
template <class Msg>
class Writer {
 public:
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  /// Publishes `msg`; false when the middleware refused it (e.g. lossless history full for
  /// longer than the profile's max_blocking_time). Nothing was sent then.
  bool write(const Msg& msg);
  /// Number of matched readers.
  int matched() const;
  /// Waits until every matched reader acknowledged everything written; false on timeout.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout);
  /// True when the writer has the bounded type and offers Fast DDS data sharing.
  bool data_sharing() const;

 private:
  friend class Participant;
  struct Impl;
  explicit Writer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Typed reader of one topic.
template <class Msg>
class Reader {
 public:
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  /// Takes the next sample into `msg` (and `meta`); false when none is waiting. A sample
  /// whose meta.valid_data is false leaves `msg` unchanged.
  bool take(Msg& msg, SampleMeta* meta = nullptr);
  /// Number of matched writers.
  int matched() const;
  /// Number of matched writers in the partition of task `task` (a reader of given tasks; 0
  /// for a task it does not read).
  int matched(const std::string& task) const;
  /// Writers (SampleMeta::publisher hashes) unmatched since the previous call.
  std::vector<std::uint64_t> take_lost_publishers();
  /// True when the reader has the bounded type and accepts Fast DDS data sharing.
  bool data_sharing() const;

 private:
  friend class Participant;
  struct Impl;
  explicit Reader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// One DDS domain participant with chorus's types and topics registered; it creates the
/// typed endpoints from the endpoint profiles of its profiles file (by name). Endpoints must
/// be destroyed before their participant.
class Participant {
 public:
  /// Loads the profiles file and joins the domain; throws DdsError (file, profile) or
  /// InputError (domain id out of range).
  explicit Participant(const ParticipantConfig& config);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// EnvSpec, latched (TRANSIENT_LOCAL).
  std::unique_ptr<Writer<EnvSpecMsg>> env_spec_writer();
  /// EnvSpec reader; `notifier` (may be null) is woken on data and matches.
  std::unique_ptr<Reader<EnvSpecMsg>> env_spec_reader(Notifier* notifier);
  /// Transition stream in flow mode `flow`; `notifier` (may be null) is woken when a reader
  /// matches or unmatches. With the actor's `spec`, batches that fit (fits_bounded_transitions)
  /// and ParticipantConfig::data_sharing, the writer has the bounded type and offers Fast DDS
  /// data sharing to readers on this host; otherwise the unbounded type, transports only. Every
  /// transition endpoint of one participant has the same type (else DdsError).
  std::unique_ptr<Writer<TransitionBatch>> transition_writer(FlowMode flow, Notifier* notifier = nullptr,
                                                             const EnvSpecMsg* spec = nullptr);
  /// Transition stream reader; must use the actor's flow mode. `spec` (the actor's EnvSpec)
  /// chooses the type as for transition_writer.
  std::unique_ptr<Reader<TransitionBatch>> transition_reader(FlowMode flow, Notifier* notifier,
                                                             const EnvSpecMsg* spec = nullptr);
  /// End of a finite stream, latched.
  std::unique_ptr<Writer<EndOfStreamMsg>> end_of_stream_writer();
  /// End-of-stream reader.
  std::unique_ptr<Reader<EndOfStreamMsg>> end_of_stream_reader(Notifier* notifier);
  /// Policy parameters of task `task`, keyed by task and actor, latched, KEEP_LAST 1, in the
  /// task's partition, OWNERSHIP EXCLUSIVE with `ownership_strength` (readers get only the
  /// strongest live learner of an instance: hot standby); throws InputError (task name not
  /// partition-safe) or DdsError (refused, e.g. by DDS-Security permissions).
  std::unique_ptr<Writer<PolicyParamsMsg>> params_writer(const std::string& task, std::int32_t ownership_strength = 0);
  /// Policy parameters reader of the partitions of `tasks` (one DDS reader each; see
  /// SampleMeta::partition_task), or of every task partition (wildcard) when `tasks` is empty.
  std::unique_ptr<Reader<PolicyParamsMsg>> params_reader(Notifier* notifier, const std::vector<std::string>& tasks = {});
  /// Learner status of task `task`, keyed by task, in the task's partition.
  std::unique_ptr<Writer<LearnerStatusMsg>> learner_status_writer(const std::string& task);
  /// Learner status reader of the partitions of `tasks`, or of every task when empty.
  std::unique_ptr<Reader<LearnerStatusMsg>> learner_status_reader(Notifier* notifier,
                                                                  const std::vector<std::string>& tasks = {});
  /// Actor status, keyed by actor id.
  std::unique_ptr<Writer<ActorStatusMsg>> actor_status_writer();
  /// Actor status reader.
  std::unique_ptr<Reader<ActorStatusMsg>> actor_status_reader(Notifier* notifier);
  /// Recorder status (chorus-record), keyed by recorder id.
  std::unique_ptr<Writer<RecorderStatusMsg>> recorder_status_writer();
  /// Recorder status reader.
  std::unique_ptr<Reader<RecorderStatusMsg>> recorder_status_reader(Notifier* notifier);

  /// The configuration in force.
  const ParticipantConfig& config() const { return config_; }
  /// True when the participant runs DDS-Security (its profile holds an identity).
  bool secure() const;

  struct Impl;

 private:
  ParticipantConfig config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace chorus::dds
