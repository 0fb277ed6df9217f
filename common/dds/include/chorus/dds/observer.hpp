#pragma once
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace chorus::monitor {

/// Steady clock of the monitor's windows and ages.
using Clock = std::chrono::steady_clock;

/// A DDS domain participant seen through discovery.
struct ParticipantInfo {
  std::string guid;                               ///< GUID prefix, "01.0f.6e.a5...."
  std::string name;                               ///< participant name (chorus-actor, ...)
  std::string vendor;                             ///< "eProsima" or the vendor id in hex
  std::uint16_t host_id = 0;                      ///< Fast DDS: bytes 2..3 of the GUID prefix
  std::uint32_t pid = 0;                          ///< process id (physical data), else its low 16 bits
  bool pid_exact = false;                         ///< pid from the announced physical data
  bool same_host = false;                         ///< host id equals this monitor's
  std::string process;                            ///< same host: /proc/PID/comm, else empty
  std::string host;                               ///< Fast DDS physical data, when announced
  std::string user;                               ///< Fast DDS physical data, when announced
  std::vector<std::string> locators;              ///< unicast metatraffic locators, "UDPv4:[ip]:port"
  std::map<std::string, std::string> properties;  ///< propagated participant properties
  bool alive = true;                              ///< false once removed or its lease expired
  std::string gone_reason;                        ///< "removed" | "lease expired (dropped)"
  Clock::time_point last_change;                  ///< discovery or removal time
};

/// A remote DataWriter or DataReader seen through discovery.
struct EndpointInfo {
  std::string guid;              ///< full GUID, "PREFIX|ENTITY"
  std::string participant_guid;  ///< GUID prefix of its participant
  std::string topic;
  std::string type;
  bool writer = true;            ///< DataWriter (true) or DataReader
  bool reliable = false;
  std::string durability;        ///< "volatile" | "transient_local" | ...
  bool alive = true;
};

/// What came with a sample beside its data.
struct SampleMeta {
  std::string writer_guid;       ///< full GUID of the writer that published it
  std::string participant_guid;  ///< its GUID prefix
  bool valid_data = true;        ///< false: an instance state change only
  std::string instance;          ///< instance handle (key hash) in hex; same for every sample of a key
  std::string instance_state;    ///< "alive" | "disposed" | "no_writers"
  double source_time = 0.0;      ///< writer's timestamp, seconds since the Unix epoch
  Clock::time_point received;    ///< when the monitor took it
  std::size_t bytes = 0;         ///< serialized (CDR) size
  std::size_t steps = 0;         ///< TransitionBatch: steps in the batch; else 0
};

/// Called from a middleware thread for every sample of a subscribed chorus topic. `data` is the
/// sample as JSON (arrays in full) when the subscription asked for it, else null.
using SampleCallback = std::function<void(const nlohmann::json& data, const SampleMeta& meta)>;

/// One sample of a Fast DDS statistics topic, flattened.
struct StatisticsSample {
  std::string topic;             ///< short name: "history2history_latency", "resent_datas", ...
  std::string entity_guid;       ///< the writer or reader measured (latency: the writer)
  std::string peer_guid;         ///< latency: the reader; traffic: the destination locator
  double value = 0.0;            ///< latency (ns), throughput (B/s); else 0
  std::uint64_t count = 0;       ///< counters: the count so far; traffic: packets
  std::uint64_t bytes = 0;       ///< traffic topics: bytes
  std::string reporter;          ///< GUID prefix of the participant that published it
  Clock::time_point received;
};

/// Called from a middleware thread for every statistics sample.
using StatisticsCallback = std::function<void(const StatisticsSample& sample)>;

/// Statistics topics `status --transport` reads (short names, without "_fastdds_statistics_").
const std::vector<std::string>& transport_statistics_topics();

/// A read-only participant of a chorus DDS domain: records discovery (participants, writers,
/// readers, with host and process) from its creation on, and subscribes on request to chorus
/// topics and Fast DDS statistics topics. It never creates a DataWriter; statistics
/// publication is switched off on it whatever the profile or FASTDDS_STATISTICS say.
class DomainObserver {
 public:
  /// Where to observe.
  struct Options {
    int domain = 0;
    std::string profiles_file;
    std::string participant_profile = "chorus.participant";
    std::string name = "chorus-monitor";
    std::string system;  ///< whose topics subscribe() reads (chorus/dds/bus.hpp partitions); empty: unnamed
  };

  /// Joins the domain; throws std::runtime_error when the profiles file, the profile or the
  /// participant cannot be loaded or created.
  explicit DomainObserver(const Options& options);
  ~DomainObserver();
  DomainObserver(const DomainObserver&) = delete;
  DomainObserver& operator=(const DomainObserver&) = delete;

  /// Participants of other processes, in discovery order (gone ones included, marked).
  std::vector<ParticipantInfo> participants() const;
  /// Endpoints of other processes (removed ones included, marked).
  std::vector<EndpointInfo> endpoints() const;
  /// The participant whose GUID prefix is `guid`, if known.
  bool find_participant(const std::string& guid, ParticipantInfo& out) const;

  /// Subscribes to chorus topic `topic` (one of chorus::dds::topics) with the reader profile
  /// that topic uses (transitions: the best-effort realtime reader, so the actor never waits
  /// on the monitor); `with_json` asks for the data as JSON. Throws std::runtime_error.
  void subscribe(const std::string& topic, bool with_json, SampleCallback callback);
  /// Subscribes to the Fast DDS statistics topics `short_names` (see StatisticsSample::topic).
  void subscribe_statistics(const std::vector<std::string>& short_names, StatisticsCallback callback);

  /// Leaves the domain: deletes every reader and the participant, after which no callback
  /// runs any more. Call it before what the callbacks use goes away; idempotent.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The chorus topics, in wire-contract order.
const std::vector<std::string>& chorus_topic_names();
/// "chorus/transitions" for "chorus/transitions" or "transitions"; empty when unknown.
std::string resolve_topic(const std::string& name);

}  // namespace chorus::monitor
