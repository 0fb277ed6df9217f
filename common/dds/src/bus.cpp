#include "chorus/dds/bus.hpp"

#include "participant_factory.hpp"

#include "chorus/data_dir.hpp"

#include <filesystem>
#include <atomic>
#include <fastrtps/config.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <optional>

#include "chorus/environment.hpp"
#include <fastcdr/Cdr.h>

#include "chorusPubSubTypes.h"
#include "chorus_bounded.h"
#include "convert.hpp"

namespace chorus::dds {
namespace fdds = eprosima::fastdds::dds;

FlowMode parse_flow_mode(const std::string& text) {
  if (text == "lossless") return FlowMode::kLossless;
  if (text == "realtime") return FlowMode::kRealtime;
  throw InputError("unknown flow mode '" + text + "' (expected lossless or realtime)");
}

const char* to_string(FlowMode mode) { return mode == FlowMode::kLossless ? "lossless" : "realtime"; }

bool is_partition_safe(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

void check_system_name(const std::string& system) {
  if (!system.empty() && !is_partition_safe(system))
    throw InputError("system name '" + system +
                     "' cannot name a DDS partition (expected 1 to 64 letters, digits, '_' or '-')");
}

std::string system_partition(const std::string& system) {
  check_system_name(system);
  return system.empty() ? std::string() : partitions::kSystemPrefix + system;
}

namespace {
/// "chorus.task." (unnamed) or "chorus.system.S.task.": what a task name or "*" follows.
std::string task_prefix(const std::string& system) {
  return system.empty() ? std::string(partitions::kTaskPrefix) : system_partition(system) + ".task.";
}
}  // namespace

std::string task_partition(const std::string& task, const std::string& system) {
  if (!is_partition_safe(task))
    throw InputError("task name '" + task +
                     "' cannot name a DDS partition (expected 1 to 64 letters, digits, '_' or '-')");
  return task_prefix(system) + task;
}

std::string fastdds_version() { return FASTRTPS_VERSION_STR; }

std::size_t transition_sequence_bound() { return CHORUS_TRANSITION_SEQUENCE_BOUND; }

bool fits_bounded_transitions(const EnvSpecMsg& spec) {
  const std::size_t widest = std::max<std::size_t>(
      {std::size_t{1}, spec.shape.observation_dim, spec.shape.action_dim, spec.shape.reward_names.size(),
       spec.shape.signal_names.size()});
  return spec.batch_size > 0 && static_cast<std::size_t>(spec.batch_size) * widest <= transition_sequence_bound();
}

std::string all_tasks_partition(const std::string& system) { return task_prefix(system) + "*"; }

std::string default_profiles_file() { return find_data_file(kDefaultProfilesFile).value_or(""); }

std::string endpoint_profiles_file(const std::string& profiles_file) {
  namespace fs = std::filesystem;
  const char* kName = "chorus-endpoints.xml";
  std::error_code ec;
  const fs::path beside = fs::path(profiles_file).parent_path() / kName;
  const fs::path chosen = fs::is_regular_file(beside, ec) ? beside : fs::path(default_profiles_file()).parent_path() / kName;
  const fs::path canonical = fs::weakly_canonical(chosen, ec);  // one path per file: Fast DDS loads it once
  return (ec ? chosen : canonical).string();
}

void load_profiles(const std::string& profiles_file) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  const std::string endpoints = endpoint_profiles_file(profiles_file);
  if (factory->load_XML_profiles_file(endpoints) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot load the Fast DDS endpoint profiles file '" + endpoints + "'");
  if (factory->load_XML_profiles_file(profiles_file) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot load Fast DDS profiles file '" + profiles_file + "' (after the endpoint profiles of " +
                   endpoints + "; it holds the transport and participant profiles only)");
}

namespace {

/// The wire type, its generated TopicDataType and its topic for each core message.
template <class Msg>
struct WireOf;
template <>
struct WireOf<EnvSpecMsg> {
  using Wire = wire::EnvSpec;
  using PubSub = wire::EnvSpecPubSubType;
  static constexpr const char* topic = topics::kEnvSpec;
};
template <>
struct WireOf<TransitionBatch> {
  using Wire = wire::TransitionBatch;
  using PubSub = wire::TransitionBatchPubSubType;
  static constexpr const char* topic = topics::kTransitions;
};
template <>
struct WireOf<EndOfStreamMsg> {
  using Wire = wire::EndOfStream;
  using PubSub = wire::EndOfStreamPubSubType;
  static constexpr const char* topic = topics::kEndOfStream;
};
template <>
struct WireOf<PolicyParamsMsg> {
  using Wire = wire::PolicyParams;
  using PubSub = wire::PolicyParamsPubSubType;
  static constexpr const char* topic = topics::kParams;
};
template <>
struct WireOf<LearnerStatusMsg> {
  using Wire = wire::LearnerStatus;
  using PubSub = wire::LearnerStatusPubSubType;
  static constexpr const char* topic = topics::kLearnerStatus;
};
template <>
struct WireOf<ActorStatusMsg> {
  using Wire = wire::ActorStatus;
  using PubSub = wire::ActorStatusPubSubType;
  static constexpr const char* topic = topics::kActorStatus;
};
template <>
struct WireOf<RecorderStatusMsg> {
  using Wire = wire::RecorderStatus;
  using PubSub = wire::RecorderStatusPubSubType;
  static constexpr const char* topic = topics::kRecorderStatus;
};

/// TransitionBatch for data sharing: the chorus_wire (de)serialization under the same type name,
/// declared bounded, with the maximum size of the bounded variant derived from the IDL
/// (chorus_bounded.idl: every sequence at most transition_sequence_bound() elements).
class BoundedTransitionBatchPubSubType final : public wire::TransitionBatchPubSubType {
 public:
  BoundedTransitionBatchPubSubType() {
    std::size_t size = max_serialized_size();
    size += eprosima::fastcdr::Cdr::alignment(size, 4);  // possible submessage alignment
    m_typeSize = static_cast<std::uint32_t>(size) + 4;    // encapsulation
  }
  bool is_bounded() const override { return true; }
  /// CDR bytes of the largest sample (without encapsulation).
  static std::size_t max_serialized_size() { return wire::bounded::TransitionBatch::getMaxCdrSerializedSize(); }
};

/// Whether an endpoint keeps its profile's data-sharing QoS or has it off.
enum class DataSharingQos { kProfile, kOff };

std::uint64_t hash_handle(const fdds::InstanceHandle_t& handle) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i < 16; ++i) h = (h ^ handle.value[i]) * 0x100000001b3ULL;
  return h;
}

eprosima::fastrtps::Duration_t to_duration(std::chrono::milliseconds ms) {
  const auto count = ms.count();
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(count / 1000),
                                        static_cast<std::uint32_t>((count % 1000) * 1000000));
}

class WriterListener final : public fdds::DataWriterListener {
 public:
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& info) override {
    matched.store(info.current_count);
    if (notifier) notifier->notify();
  }
  std::atomic<int> matched{0};
  Notifier* notifier = nullptr;  ///< woken on every match change when set
};

class ReaderListener final : public fdds::DataReaderListener {
 public:
  explicit ReaderListener(Notifier* notifier) : notifier_(notifier) {}
  void on_data_available(fdds::DataReader*) override {
    if (notifier_) notifier_->notify();
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& info) override {
    matched.store(info.current_count);
    if (info.current_count_change < 0) {
      std::lock_guard<std::mutex> lock(mutex);
      lost.push_back(hash_handle(info.last_publication_handle));
    }
    if (notifier_) notifier_->notify();
  }
  std::atomic<int> matched{0};
  std::mutex mutex;
  std::vector<std::uint64_t> lost;

 private:
  Notifier* notifier_;
};

}  // namespace

struct Participant::Impl {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  std::map<std::string, fdds::Topic*> topics;
  std::string security_dir;  ///< directory of the DDS-Security permissions document; empty: not secure
  std::string system;        ///< ParticipantConfig::system
  bool data_sharing = true;  ///< ParticipantConfig::data_sharing
  int transitions_bounded = -1;  ///< the registered TransitionBatch type: 1 bounded, 0 unbounded, -1 none yet

  /// Registers the TransitionBatch type (bounded or not) and topic on first use; DdsError when
  /// the other variant is registered already.
  void transition_topic(bool bounded) {
    if (transitions_bounded == static_cast<int>(bounded)) return;
    if (transitions_bounded >= 0)
      throw DdsError(std::string("this participant carries the transition stream with the ") +
                     (transitions_bounded ? "bounded" : "unbounded") + " type already; it cannot also use the " +
                     (bounded ? "bounded" : "unbounded") + " one");
    if (bounded) add_topic<TransitionBatch>(new BoundedTransitionBatchPubSubType());
    else add_topic<TransitionBatch>(new wire::TransitionBatchPubSubType());
    transitions_bounded = static_cast<int>(bounded);
  }

  template <class Msg>
  void add_topic(fdds::TopicDataType* data_type = new typename WireOf<Msg>::PubSub()) {
    fdds::TypeSupport type(data_type);
    if (type.register_type(participant) != ReturnCode_t::RETCODE_OK)
      throw DdsError(std::string("cannot register the type of topic ") + WireOf<Msg>::topic);
    fdds::Topic* topic = participant->create_topic(WireOf<Msg>::topic, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!topic) throw DdsError(std::string("cannot create topic ") + WireOf<Msg>::topic);
    topics[WireOf<Msg>::topic] = topic;
  }

  /// The likely reason an endpoint of `topic` in `partition` was refused: the permissions of
  /// a secure participant, else a profile missing from the profiles file.
  std::string refusal_reason(const char* what, const std::string& topic, const std::string& partition) const {
    const std::string where = partition.empty() ? " in the default partition" : " in partition " + partition;
    if (security_dir.empty()) return "is the profile in the profiles file?";
    return "DDS-Security refused it: the permissions of the identity in " + security_dir + " do not allow " + what +
           " " + topic + where + " (see " + security_dir +
           "/permissions.xml: wrong role, a learner identity of another task, or documents that do not cover "
           "domain " + std::to_string(participant->get_domain_id()) + " (make-identities --domains); make one "
           "with deploy/security/make-identities NAME:learner:TASK)";
  }

  /// A writer of `profile`; in partition `partition` (own publisher) unless empty (then in the
  /// system's partition); `notifier` (may be null) is woken on matches; with `strength`, that
  /// OWNERSHIP_STRENGTH instead of the profile's.
  template <class Msg>
  std::unique_ptr<typename Writer<Msg>::Impl> writer(const std::string& profile, const std::string& partition = {},
                                                     Notifier* notifier = nullptr,
                                                     std::optional<std::int32_t> strength = std::nullopt,
                                                     DataSharingQos sharing = DataSharingQos::kProfile);
  /// A reader of `profile`: one DDS reader per task partition of `tasks` (own subscribers),
  /// the wildcard of every task partition when `task_partitioned` and `tasks` is empty, else
  /// one reader in the default partition.
  template <class Msg>
  std::unique_ptr<typename Reader<Msg>::Impl> reader(const std::string& profile, Notifier* notifier,
                                                     bool task_partitioned = false,
                                                     const std::vector<std::string>& tasks = {},
                                                     DataSharingQos sharing = DataSharingQos::kProfile);
};

template <class Msg>
struct Writer<Msg>::Impl {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  bool own_publisher = false;  ///< a publisher of its own (partition), deleted with the writer
  fdds::DataWriter* writer = nullptr;
  WriterListener listener;
  typename WireOf<Msg>::Wire sample;
  std::size_t max_serialized = 0;  ///< > 0: the bounded type's largest sample (CDR bytes)
  ~Impl() {
    if (writer) publisher->delete_datawriter(writer);
    if (own_publisher) participant->delete_publisher(publisher);
  }
};

/// One DDS reader of a chorus Reader (one per task partition).
struct ReaderEndpoint {
  explicit ReaderEndpoint(Notifier* notifier) : listener(notifier) {}
  ~ReaderEndpoint() {
    if (reader) subscriber->delete_datareader(reader);
    if (own_subscriber) participant->delete_subscriber(subscriber);
  }
  fdds::DomainParticipant* participant = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  bool own_subscriber = false;  ///< a subscriber of its own (partition), deleted with the reader
  fdds::DataReader* reader = nullptr;
  ReaderListener listener;
  std::string task;  ///< the task of the reader's partition; empty for wildcard/default
};

template <class Msg>
struct Reader<Msg>::Impl {
  std::vector<std::unique_ptr<ReaderEndpoint>> endpoints;
  std::size_t next = 0;  ///< endpoint take() tries first (round robin between partitions)
  typename WireOf<Msg>::Wire sample;
  bool bounded = false;  ///< the bounded type (data sharing accepted)
};

template <class Msg>
std::unique_ptr<typename Writer<Msg>::Impl> Participant::Impl::writer(const std::string& profile,
                                                                      const std::string& partition,
                                                                      Notifier* notifier,
                                                                      std::optional<std::int32_t> strength,
                                                                      DataSharingQos sharing) {
  auto impl = std::make_unique<typename Writer<Msg>::Impl>();
  impl->listener.notifier = notifier;
  impl->participant = participant;
  impl->publisher = publisher;
  if (!partition.empty()) {
    fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
    qos.partition().push_back(partition.c_str());
    impl->publisher = participant->create_publisher(qos);
    if (!impl->publisher) throw DdsError("cannot create a publisher in partition " + partition);
    impl->own_publisher = true;
  }
  fdds::DataWriterQos qos;
  if (impl->publisher->get_datawriter_qos_from_profile(profile, qos) == ReturnCode_t::RETCODE_OK) {
    if (strength) qos.ownership_strength().value = static_cast<std::uint32_t>(*strength);
    if (sharing == DataSharingQos::kOff) qos.data_sharing().off();
    impl->writer = impl->publisher->create_datawriter(topics.at(WireOf<Msg>::topic), qos, &impl->listener,
                                                      fdds::StatusMask::publication_matched());
  }
  if (!impl->writer)
    throw DdsError(std::string("cannot create a writer of ") + WireOf<Msg>::topic + " with profile '" + profile +
                   "': " + refusal_reason("publishing", WireOf<Msg>::topic, partition));
  return impl;
}

template <class Msg>
std::unique_ptr<typename Reader<Msg>::Impl> Participant::Impl::reader(const std::string& profile, Notifier* notifier,
                                                                      bool task_partitioned,
                                                                      const std::vector<std::string>& tasks,
                                                                      DataSharingQos sharing) {
  auto impl = std::make_unique<typename Reader<Msg>::Impl>();
  std::vector<std::pair<std::string, std::string>> parts;  // (task, partition)
  if (!task_partitioned) parts.emplace_back("", "");
  else if (tasks.empty()) parts.emplace_back("", all_tasks_partition(system));
  else
    for (const std::string& task : tasks) parts.emplace_back(task, task_partition(task, system));
  for (const auto& [task, partition] : parts) {
    auto endpoint = std::make_unique<ReaderEndpoint>(notifier);
    endpoint->participant = participant;
    endpoint->subscriber = subscriber;
    endpoint->task = task;
    if (!partition.empty()) {
      fdds::SubscriberQos qos = fdds::SUBSCRIBER_QOS_DEFAULT;
      qos.partition().push_back(partition.c_str());
      endpoint->subscriber = participant->create_subscriber(qos);
      if (!endpoint->subscriber) throw DdsError("cannot create a subscriber in partition " + partition);
      endpoint->own_subscriber = true;
    }
    fdds::Topic* topic = topics.at(WireOf<Msg>::topic);
    const fdds::StatusMask mask = fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched();
    if (sharing == DataSharingQos::kOff) {
      fdds::DataReaderQos qos;
      if (endpoint->subscriber->get_datareader_qos_from_profile(profile, qos) == ReturnCode_t::RETCODE_OK) {
        qos.data_sharing().off();
        endpoint->reader = endpoint->subscriber->create_datareader(topic, qos, &endpoint->listener, mask);
      }
    } else {
      endpoint->reader = endpoint->subscriber->create_datareader_with_profile(topic, profile, &endpoint->listener, mask);
    }
    if (!endpoint->reader)
      throw DdsError(std::string("cannot create a reader of ") + WireOf<Msg>::topic + " with profile '" + profile +
                     "': " + refusal_reason("subscribing to", WireOf<Msg>::topic, partition));
    impl->endpoints.push_back(std::move(endpoint));
  }
  return impl;
}

template <class Msg>
Writer<Msg>::Writer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
template <class Msg>
Writer<Msg>::~Writer() = default;

template <class Msg>
bool Writer<Msg>::write(const Msg& msg) {
  to_wire(msg, impl_->sample);
  if (impl_->max_serialized > 0) {
    const std::size_t size = WireOf<Msg>::Wire::getCdrSerializedSize(impl_->sample);
    if (size > impl_->max_serialized)
      throw DdsError(std::string("a sample of ") + WireOf<Msg>::topic + " of " + std::to_string(size) +
                     " CDR bytes exceeds the bounded type's " + std::to_string(impl_->max_serialized) +
                     " (each sequence at most " + std::to_string(transition_sequence_bound()) +
                     " elements); an actor whose batches do not fit must use the unbounded type");
  }
  return impl_->writer->write(&impl_->sample);  // Fast DDS 2.x: bool
}

template <class Msg>
bool Writer<Msg>::data_sharing() const {
  return impl_->max_serialized > 0;
}

template <class Msg>
bool Reader<Msg>::data_sharing() const {
  return impl_->bounded;
}

template <class Msg>
int Writer<Msg>::matched() const {
  return impl_->listener.matched.load();
}

template <class Msg>
bool Writer<Msg>::wait_for_acknowledgments(std::chrono::milliseconds timeout) {
  return impl_->writer->wait_for_acknowledgments(to_duration(timeout)) == ReturnCode_t::RETCODE_OK;
}

template <class Msg>
Reader<Msg>::Reader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
template <class Msg>
Reader<Msg>::~Reader() = default;

template <class Msg>
bool Reader<Msg>::take(Msg& msg, SampleMeta* meta) {
  fdds::SampleInfo info;
  const std::size_t n = impl_->endpoints.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = (impl_->next + i) % n;
    ReaderEndpoint& endpoint = *impl_->endpoints[k];
    if (endpoint.reader->take_next_sample(&impl_->sample, &info) != ReturnCode_t::RETCODE_OK) continue;
    impl_->next = (k + 1) % n;
    if (info.valid_data) from_wire(impl_->sample, msg);
    if (meta) {
      meta->publisher = hash_handle(info.publication_handle);
      meta->valid_data = info.valid_data;
      meta->alive = info.instance_state == fdds::ALIVE_INSTANCE_STATE;
      meta->partition_task = endpoint.task.empty() ? nullptr : &endpoint.task;
      meta->source_time_ns = info.source_timestamp.to_ns();
    }
    return true;
  }
  return false;
}

template <class Msg>
int Reader<Msg>::matched() const {
  int matched = 0;
  for (const auto& endpoint : impl_->endpoints) matched += endpoint->listener.matched.load();
  return matched;
}

template <class Msg>
int Reader<Msg>::matched(const std::string& task) const {
  int matched = 0;
  for (const auto& endpoint : impl_->endpoints)
    if (endpoint->task == task) matched += endpoint->listener.matched.load();
  return matched;
}

template <class Msg>
std::vector<std::uint64_t> Reader<Msg>::take_lost_publishers() {
  std::vector<std::uint64_t> lost;
  for (const auto& endpoint : impl_->endpoints) {
    std::lock_guard<std::mutex> lock(endpoint->listener.mutex);
    lost.insert(lost.end(), endpoint->listener.lost.begin(), endpoint->listener.lost.end());
    endpoint->listener.lost.clear();
  }
  return lost;
}

eprosima::fastdds::dds::DomainParticipant* create_domain_participant(const ParticipantConfig& config,
                                                                      std::string& security_dir) {
  if (config.domain < 0 || config.domain > kMaxDomainId)
    throw InputError("domain id " + std::to_string(config.domain) + " out of range [0, " +
                     std::to_string(kMaxDomainId) + "]");
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  load_profiles(config.profiles_file);
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(config.participant_profile, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError("no participant profile '" + config.participant_profile + "' in '" + config.profiles_file + "'");
  qos.name(config.name);
  check_system_name(config.system);
  if (!config.system.empty())  // propagated: chorus-monitor lists the systems on a domain
    qos.properties().properties().emplace_back(partitions::kSystemProperty, config.system, true);
  for (const auto& property : qos.properties().properties())
    if (property.name() == "dds.sec.access.builtin.Access-Permissions.permissions") {
      std::string path = property.value();
      if (path.rfind("file://", 0) == 0) path = path.substr(7);
      const auto slash = path.rfind('/');
      security_dir = slash == std::string::npos ? std::string(".") : path.substr(0, slash);
    }
  fdds::DomainParticipant* participant = factory->create_participant(static_cast<fdds::DomainId_t>(config.domain), qos);
  if (!participant) {
    std::string message = "cannot create a participant on domain " + std::to_string(config.domain);
    if (!security_dir.empty())
      message += " with the DDS-Security identity in " + security_dir +
                 " (profiles " + config.profiles_file +
                 "): Fast DDS refused it; likely an expired or foreign certificate, a permissions or governance "
                 "document that is tampered, expired or signed by another CA, or permissions that do not cover "
                 "domain " + std::to_string(config.domain) + "; run deploy/security/check-identity " +
                 config.profiles_file + " for the reason";
    throw DdsError(message);
  }
  return participant;
}

Participant::Participant(const ParticipantConfig& config) : config_(config), impl_(std::make_unique<Impl>()) {
  impl_->participant = create_domain_participant(config, impl_->security_dir);
  impl_->data_sharing = config.data_sharing;
  impl_->system = config.system;
  // The system-wide topics: the default partition, or the named system's own.
  fdds::PublisherQos publisher_qos = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos subscriber_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (const std::string partition = system_partition(config.system); !partition.empty()) {
    publisher_qos.partition().push_back(partition.c_str());
    subscriber_qos.partition().push_back(partition.c_str());
  }
  impl_->publisher = impl_->participant->create_publisher(publisher_qos);
  impl_->subscriber = impl_->participant->create_subscriber(subscriber_qos);
  if (!impl_->publisher || !impl_->subscriber) throw DdsError("cannot create a publisher/subscriber");
  impl_->add_topic<EnvSpecMsg>();
  // TransitionBatch: on the first transition endpoint (Impl::transition_topic), bounded or not.
  impl_->add_topic<EndOfStreamMsg>();
  impl_->add_topic<PolicyParamsMsg>();
  impl_->add_topic<LearnerStatusMsg>();
  impl_->add_topic<ActorStatusMsg>();
  impl_->add_topic<RecorderStatusMsg>();
}

bool Participant::secure() const { return !impl_->security_dir.empty(); }

Participant::~Participant() {
  if (impl_->participant) {
    impl_->participant->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
  }
}

namespace {
const char* transitions_profile(FlowMode flow, bool writer) {
  if (flow == FlowMode::kLossless)
    return writer ? "chorus.transitions.lossless.writer" : "chorus.transitions.lossless.reader";
  return writer ? "chorus.transitions.realtime.writer" : "chorus.transitions.realtime.reader";
}
}  // namespace

std::unique_ptr<Writer<EnvSpecMsg>> Participant::env_spec_writer() {
  return std::unique_ptr<Writer<EnvSpecMsg>>(
      new Writer<EnvSpecMsg>(impl_->writer<EnvSpecMsg>("chorus.latched.writer")));
}
std::unique_ptr<Reader<EnvSpecMsg>> Participant::env_spec_reader(Notifier* notifier) {
  return std::unique_ptr<Reader<EnvSpecMsg>>(
      new Reader<EnvSpecMsg>(impl_->reader<EnvSpecMsg>("chorus.latched.reader", notifier)));
}
std::unique_ptr<Writer<TransitionBatch>> Participant::transition_writer(FlowMode flow, Notifier* notifier,
                                                                       const EnvSpecMsg* spec) {
  const bool bounded = impl_->data_sharing && spec && fits_bounded_transitions(*spec);
  impl_->transition_topic(bounded);
  auto impl = impl_->writer<TransitionBatch>(transitions_profile(flow, true), {}, notifier, std::nullopt,
                                             bounded ? DataSharingQos::kProfile : DataSharingQos::kOff);
  if (bounded) impl->max_serialized = BoundedTransitionBatchPubSubType::max_serialized_size();
  return std::unique_ptr<Writer<TransitionBatch>>(new Writer<TransitionBatch>(std::move(impl)));
}
std::unique_ptr<Reader<TransitionBatch>> Participant::transition_reader(FlowMode flow, Notifier* notifier,
                                                                       const EnvSpecMsg* spec) {
  const bool bounded = impl_->data_sharing && spec && fits_bounded_transitions(*spec);
  impl_->transition_topic(bounded);
  auto impl = impl_->reader<TransitionBatch>(transitions_profile(flow, false), notifier, false, {},
                                             bounded ? DataSharingQos::kProfile : DataSharingQos::kOff);
  impl->bounded = bounded;
  return std::unique_ptr<Reader<TransitionBatch>>(new Reader<TransitionBatch>(std::move(impl)));
}
std::unique_ptr<Writer<EndOfStreamMsg>> Participant::end_of_stream_writer() {
  return std::unique_ptr<Writer<EndOfStreamMsg>>(
      new Writer<EndOfStreamMsg>(impl_->writer<EndOfStreamMsg>("chorus.latched.writer")));
}
std::unique_ptr<Reader<EndOfStreamMsg>> Participant::end_of_stream_reader(Notifier* notifier) {
  return std::unique_ptr<Reader<EndOfStreamMsg>>(
      new Reader<EndOfStreamMsg>(impl_->reader<EndOfStreamMsg>("chorus.latched.reader", notifier)));
}
std::unique_ptr<Writer<PolicyParamsMsg>> Participant::params_writer(const std::string& task,
                                                                    std::int32_t ownership_strength) {
  return std::unique_ptr<Writer<PolicyParamsMsg>>(new Writer<PolicyParamsMsg>(impl_->writer<PolicyParamsMsg>(
      "chorus.params.writer", task_partition(task, config_.system), nullptr, ownership_strength)));
}
std::unique_ptr<Reader<PolicyParamsMsg>> Participant::params_reader(Notifier* notifier,
                                                                    const std::vector<std::string>& tasks) {
  return std::unique_ptr<Reader<PolicyParamsMsg>>(
      new Reader<PolicyParamsMsg>(impl_->reader<PolicyParamsMsg>("chorus.params.reader", notifier, true, tasks)));
}
std::unique_ptr<Writer<LearnerStatusMsg>> Participant::learner_status_writer(const std::string& task) {
  return std::unique_ptr<Writer<LearnerStatusMsg>>(
      new Writer<LearnerStatusMsg>(
          impl_->writer<LearnerStatusMsg>("chorus.status.writer", task_partition(task, config_.system))));
}
std::unique_ptr<Reader<LearnerStatusMsg>> Participant::learner_status_reader(Notifier* notifier,
                                                                            const std::vector<std::string>& tasks) {
  return std::unique_ptr<Reader<LearnerStatusMsg>>(
      new Reader<LearnerStatusMsg>(impl_->reader<LearnerStatusMsg>("chorus.status.reader", notifier, true, tasks)));
}
std::unique_ptr<Writer<ActorStatusMsg>> Participant::actor_status_writer() {
  return std::unique_ptr<Writer<ActorStatusMsg>>(
      new Writer<ActorStatusMsg>(impl_->writer<ActorStatusMsg>("chorus.status.writer")));
}
std::unique_ptr<Reader<ActorStatusMsg>> Participant::actor_status_reader(Notifier* notifier) {
  return std::unique_ptr<Reader<ActorStatusMsg>>(
      new Reader<ActorStatusMsg>(impl_->reader<ActorStatusMsg>("chorus.status.reader", notifier)));
}
std::unique_ptr<Writer<RecorderStatusMsg>> Participant::recorder_status_writer() {
  return std::unique_ptr<Writer<RecorderStatusMsg>>(
      new Writer<RecorderStatusMsg>(impl_->writer<RecorderStatusMsg>("chorus.status.writer")));
}
std::unique_ptr<Reader<RecorderStatusMsg>> Participant::recorder_status_reader(Notifier* notifier) {
  return std::unique_ptr<Reader<RecorderStatusMsg>>(
      new Reader<RecorderStatusMsg>(impl_->reader<RecorderStatusMsg>("chorus.status.reader", notifier)));
}

template class Writer<EnvSpecMsg>;
template class Writer<TransitionBatch>;
template class Writer<EndOfStreamMsg>;
template class Writer<PolicyParamsMsg>;
template class Writer<LearnerStatusMsg>;
template class Writer<ActorStatusMsg>;
template class Writer<RecorderStatusMsg>;
template class Reader<EnvSpecMsg>;
template class Reader<TransitionBatch>;
template class Reader<EndOfStreamMsg>;
template class Reader<PolicyParamsMsg>;
template class Reader<LearnerStatusMsg>;
template class Reader<ActorStatusMsg>;
template class Reader<RecorderStatusMsg>;

}  // namespace chorus::dds
