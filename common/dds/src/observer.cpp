#include "chorus/dds/observer.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/Locator.h>
#include <fastdds/statistics/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/statistics/topic_names.hpp>
#include <fastrtps/utils/IPLocator.h>

#include "chorus/dds/bus.hpp"
#include "chorusPubSubTypes.h"
#include "fastdds_statisticsPubSubTypes.h"
#include "wire_json.hpp"

namespace chorus::monitor {
namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
namespace stats = chorus_monitor::fastdds_statistics;

namespace {

constexpr const char* kStatisticsPrefix = "_fastdds_statistics_";

std::string hex_bytes(const unsigned char* bytes, std::size_t n, bool pad) {
  std::string out;
  char buffer[4];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buffer, sizeof buffer, pad ? "%02x" : "%x", bytes[i]);
    if (i) out += '.';
    out += buffer;
  }
  return out;
}

std::string prefix_text(const rtps::GuidPrefix_t& prefix) { return hex_bytes(prefix.value, 12, true); }
std::string guid_text(const rtps::GUID_t& guid) {
  return prefix_text(guid.guidPrefix) + "|" + hex_bytes(guid.entityId.value, 4, false);
}
std::string stats_prefix_text(const stats::detail::GUID_s& guid) {
  return hex_bytes(guid.guidPrefix().value().data(), 12, true);
}
std::string stats_guid_text(const stats::detail::GUID_s& guid) {
  return stats_prefix_text(guid) + "|" + hex_bytes(guid.entityId().value().data(), 4, false);
}

std::string locator_text(const rtps::Locator_t& locator) {
  using rtps::IPLocator;
  switch (locator.kind) {
    case LOCATOR_KIND_UDPv4:
      return "UDPv4:" + IPLocator::toIPv4string(locator) + ":" + std::to_string(locator.port);
    case LOCATOR_KIND_UDPv6:
      return "UDPv6:[" + IPLocator::toIPv6string(locator) + "]:" + std::to_string(locator.port);
    case LOCATOR_KIND_SHM:
      return "SHM:" + std::to_string(locator.port);
    default:
      return "kind" + std::to_string(locator.kind) + ":" + std::to_string(locator.port);
  }
}

std::string stats_locator_text(const stats::detail::Locator_s& locator) {
  rtps::Locator_t l;
  l.kind = locator.kind();
  l.port = locator.port();
  std::copy(locator.address().begin(), locator.address().end(), l.address);
  return locator_text(l);
}

std::uint16_t host_id_of(const rtps::GuidPrefix_t& prefix) {
  return static_cast<std::uint16_t>(prefix.value[2] | (prefix.value[3] << 8));
}
/// Fast DDS 2.9 puts the low 16 bits of the process id in bytes 4..5 of the GUID prefix.
std::uint32_t pid_bits_of(const rtps::GuidPrefix_t& prefix) {
  return static_cast<std::uint32_t>(prefix.value[4]) | (static_cast<std::uint32_t>(prefix.value[5]) << 8);
}

std::string process_name(std::uint32_t pid) {
  std::ifstream comm("/proc/" + std::to_string(pid) + "/comm");
  std::string name;
  std::getline(comm, name);
  return name;
}

std::string durability_text(fdds::DurabilityQosPolicyKind kind) {
  switch (kind) {
    case fdds::VOLATILE_DURABILITY_QOS: return "volatile";
    case fdds::TRANSIENT_LOCAL_DURABILITY_QOS: return "transient_local";
    case fdds::TRANSIENT_DURABILITY_QOS: return "transient";
    case fdds::PERSISTENT_DURABILITY_QOS: return "persistent";
  }
  return "unknown";
}

/// The reader profile of each chorus topic (deploy/qos/*.xml).
const char* reader_profile(const std::string& topic) {
  namespace t = chorus::dds::topics;
  if (topic == t::kTransitions) return "chorus.transitions.realtime.reader";
  if (topic == t::kParams) return "chorus.params.reader";
  if (topic == t::kLearnerStatus || topic == t::kActorStatus || topic == t::kRecorderStatus) return "chorus.status.reader";
  return "chorus.latched.reader";
}

std::size_t steps_of(const chorus::wire::TransitionBatch& batch) { return batch.behavior_prob().size(); }
template <class Wire>
std::size_t steps_of(const Wire&) {
  return 0;
}

/// A DataReader of one topic whose samples go, flattened, to a callback.
class SubscriptionBase : public fdds::DataReaderListener {
 public:
  ~SubscriptionBase() override = default;
  fdds::DataReader* reader = nullptr;
};

template <class PubSub, class Wire>
class ChorusSubscription final : public SubscriptionBase {
 public:
  ChorusSubscription(bool with_json, SampleCallback callback, fdds::TopicDataType* type)
      : with_json_(with_json), callback_(std::move(callback)), type_(type) {}

  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      SampleMeta meta;
      meta.received = Clock::now();
      const rtps::GUID_t writer = info.sample_identity.writer_guid();
      meta.writer_guid = guid_text(writer);
      meta.participant_guid = prefix_text(writer.guidPrefix);
      meta.valid_data = info.valid_data;
      meta.instance = hex_bytes(info.instance_handle.value, 16, true);
      meta.instance_state = info.instance_state == fdds::ALIVE_INSTANCE_STATE                 ? "alive"
                            : info.instance_state == fdds::NOT_ALIVE_DISPOSED_INSTANCE_STATE ? "disposed"
                                                                                              : "no_writers";
      meta.source_time = static_cast<double>(info.source_timestamp.seconds()) +
                         static_cast<double>(info.source_timestamp.nanosec()) * 1e-9;
      nlohmann::json data;
      if (info.valid_data) {
        meta.bytes = type_->getSerializedSizeProvider(&sample_)();
        meta.steps = steps_of(sample_);
        if (with_json_) data = to_json(sample_);
      }
      callback_(data, meta);
    }
  }

 private:
  bool with_json_;
  SampleCallback callback_;
  fdds::TopicDataType* type_;
  Wire sample_;
};

void flatten(const stats::WriterReaderData& d, StatisticsSample& s) {
  s.entity_guid = stats_guid_text(d.writer_guid());
  s.peer_guid = stats_guid_text(d.reader_guid());
  s.value = d.data();
}
void flatten(const stats::Locator2LocatorData& d, StatisticsSample& s) {
  s.entity_guid = stats_locator_text(d.src_locator());
  s.peer_guid = stats_locator_text(d.dst_locator());
  s.value = d.data();
}
void flatten(const stats::EntityData& d, StatisticsSample& s) {
  s.entity_guid = stats_guid_text(d.guid());
  s.value = d.data();
}
void flatten(const stats::Entity2LocatorTraffic& d, StatisticsSample& s) {
  s.entity_guid = stats_guid_text(d.src_guid());
  s.peer_guid = stats_locator_text(d.dst_locator());
  s.count = d.packet_count();
  s.bytes = d.byte_count();
}
void flatten(const stats::EntityCount& d, StatisticsSample& s) {
  s.entity_guid = stats_guid_text(d.guid());
  s.count = d.count();
}
void flatten(const stats::DiscoveryTime& d, StatisticsSample& s) {
  s.entity_guid = stats_guid_text(d.remote_entity_guid());
  s.peer_guid = stats_guid_text(d.local_participant_guid());
  s.count = d.time();
}
void flatten(const stats::SampleIdentityCount& d, StatisticsSample& s) {
  s.entity_guid = stats_guid_text(d.sample_id().writer_guid());
  s.count = d.count();
}

template <class PubSub, class Wire>
class StatisticsSubscription final : public SubscriptionBase {
 public:
  StatisticsSubscription(std::string short_name, StatisticsCallback callback)
      : short_name_(std::move(short_name)), callback_(std::move(callback)) {}

  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      StatisticsSample s;
      s.topic = short_name_;
      s.received = Clock::now();
      s.reporter = prefix_text(info.sample_identity.writer_guid().guidPrefix);
      flatten(sample_, s);
      callback_(s);
    }
  }

 private:
  std::string short_name_;
  StatisticsCallback callback_;
  Wire sample_;
};

/// The physical data (host, user, process) each statistics-enabled participant announces once.
class PhysicalDataSubscription final : public SubscriptionBase {
 public:
  explicit PhysicalDataSubscription(std::function<void(const stats::PhysicalData&)> callback)
      : callback_(std::move(callback)) {}

  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) callback_(sample_);
  }

 private:
  std::function<void(const stats::PhysicalData&)> callback_;
  stats::PhysicalData sample_;
};

}  // namespace

const std::vector<std::string>& chorus_topic_names() {
  namespace t = chorus::dds::topics;
  static const std::vector<std::string> names = {t::kEnvSpec, t::kTransitions, t::kEndOfStream,
                                                 t::kParams, t::kLearnerStatus, t::kActorStatus,
                                                 t::kRecorderStatus};
  return names;
}

std::string resolve_topic(const std::string& name) {
  for (const auto& topic : chorus_topic_names())
    if (name == topic || "chorus/" + name == topic) return topic;
  return "";
}

const std::vector<std::string>& transport_statistics_topics() {
  static const std::vector<std::string> names = {
      "history2history_latency", "publication_throughput", "subscription_throughput", "resent_datas",
      "rtps_lost",               "rtps_sent",              "heartbeat_count",         "acknack_count",
      "gap_count",               "data_count"};
  return names;
}

struct DomainObserver::Impl final : public fdds::DomainParticipantListener {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  fdds::Subscriber* task_subscriber = nullptr;  ///< the system's task wildcard: params, learner status
  fdds::Subscriber* system_subscriber = nullptr;  ///< the system's partition: the other chorus topics
  rtps::GuidPrefix_t own_prefix;
  std::once_flag own_prefix_once;
  std::map<std::string, fdds::Topic*> topics;
  std::vector<std::unique_ptr<SubscriptionBase>> subscriptions;
  std::mutex subscribe_mutex;

  mutable std::mutex mutex;
  std::vector<ParticipantInfo> participant_list;
  std::map<std::string, std::size_t> participant_index;
  std::vector<EndpointInfo> endpoint_list;
  std::map<std::string, std::size_t> endpoint_index;
  std::map<std::string, std::array<std::string, 3>> physical;  // prefix -> host, user, process

  bool is_own_process(const rtps::GuidPrefix_t& prefix) const {
    return std::equal(prefix.value + 2, prefix.value + 6, own_prefix.value + 2) &&
           std::equal(prefix.value + 6, prefix.value + 8, own_prefix.value + 6);
  }

  /// Discovery callbacks can run before create_participant() returns: take our own GUID
  /// prefix from the participant they are called on.
  void learn_own_prefix(fdds::DomainParticipant* self) {
    std::call_once(own_prefix_once, [&] { own_prefix = self->guid().guidPrefix; });
  }

  void on_participant_discovery(fdds::DomainParticipant* self, rtps::ParticipantDiscoveryInfo&& info) override {
    learn_own_prefix(self);
    const auto& data = info.info;
    const rtps::GuidPrefix_t& prefix = data.m_guid.guidPrefix;
    if (is_own_process(prefix)) return;
    const std::string key = prefix_text(prefix);
    std::lock_guard<std::mutex> lock(mutex);
    auto found = participant_index.find(key);
    if (found == participant_index.end()) {
      found = participant_index.emplace(key, participant_list.size()).first;
      participant_list.emplace_back();
    }
    ParticipantInfo& p = participant_list[found->second];
    p.last_change = Clock::now();
    using Status = rtps::ParticipantDiscoveryInfo;
    if (info.status == Status::REMOVED_PARTICIPANT || info.status == Status::DROPPED_PARTICIPANT) {
      p.alive = false;
      p.gone_reason = info.status == Status::REMOVED_PARTICIPANT ? "removed" : "lease expired (dropped)";
      for (auto& e : endpoint_list)
        if (e.participant_guid == key) e.alive = false;
      return;
    }
    p.guid = key;
    p.alive = true;
    p.gone_reason.clear();
    p.name = data.m_participantName.to_string();
    const auto& vendor = data.m_VendorId;
    p.vendor = (vendor[0] == 0x01 && vendor[1] == 0x0f) ? "eProsima" : hex_bytes(vendor.data(), 2, true);
    p.host_id = host_id_of(prefix);
    p.same_host = p.host_id == host_id_of(own_prefix);
    p.locators.clear();
    for (const auto& locator : data.metatraffic_locators.unicast) p.locators.push_back(locator_text(locator));
    for (const auto& locator : data.default_locators.unicast) {
      const std::string text = locator_text(locator);
      if (std::find(p.locators.begin(), p.locators.end(), text) == p.locators.end()) p.locators.push_back(text);
    }
    p.properties.clear();
    for (auto it = data.m_properties.begin(); it != data.m_properties.end(); ++it)
      p.properties[it->first()] = it->second();
    p.pid = pid_bits_of(prefix);
    p.pid_exact = false;
    if (auto pid = p.properties.find("fastdds.physical_data.process"); pid != p.properties.end()) {
      try {
        p.pid = static_cast<std::uint32_t>(std::stoul(pid->second));
        p.pid_exact = true;
      } catch (const std::exception&) {
      }
    }
    if (p.same_host && p.pid_exact && p.process.empty()) p.process = process_name(p.pid);
    if (auto ph = physical.find(key); ph != physical.end()) {
      p.host = ph->second[0];
      p.user = ph->second[1];
    }
    if (auto h = p.properties.find("fastdds.physical_data.host"); h != p.properties.end() && !h->second.empty())
      p.host = h->second;
    if (auto u = p.properties.find("fastdds.physical_data.user"); u != p.properties.end() && !u->second.empty())
      p.user = u->second;
  }

  template <class ProxyData>
  void on_endpoint(const ProxyData& data, bool writer, bool removed) {
    const rtps::GUID_t& guid = data.guid();
    if (is_own_process(guid.guidPrefix)) return;
    const std::string key = guid_text(guid);
    std::lock_guard<std::mutex> lock(mutex);
    auto found = endpoint_index.find(key);
    if (found == endpoint_index.end()) {
      found = endpoint_index.emplace(key, endpoint_list.size()).first;
      endpoint_list.emplace_back();
    }
    EndpointInfo& e = endpoint_list[found->second];
    if (removed) {
      e.alive = false;
      return;
    }
    e.guid = key;
    e.participant_guid = prefix_text(guid.guidPrefix);
    e.topic = data.topicName().to_string();
    e.type = data.typeName().to_string();
    e.writer = writer;
    e.reliable = data.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
    e.durability = durability_text(data.m_qos.m_durability.kind);
    e.alive = true;
  }

  void on_publisher_discovery(fdds::DomainParticipant* self, rtps::WriterDiscoveryInfo&& info) override {
    learn_own_prefix(self);
    on_endpoint(info.info, true, info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER);
  }
  void on_subscriber_discovery(fdds::DomainParticipant* self, rtps::ReaderDiscoveryInfo&& info) override {
    learn_own_prefix(self);
    on_endpoint(info.info, false, info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER);
  }

  fdds::Topic* topic(const std::string& name, fdds::TypeSupport type) {
    if (auto it = topics.find(name); it != topics.end()) return it->second;
    if (type.register_type(participant) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("cannot register type " + type.get_type_name());
    fdds::Topic* t = participant->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error("cannot create topic " + name);
    topics[name] = t;
    return t;
  }

  template <class PubSub, class Wire>
  void subscribe_chorus(const std::string& name, bool with_json, SampleCallback callback) {
    fdds::TypeSupport type(new PubSub());
    fdds::Topic* t = topic(name, type);
    auto sub = std::make_unique<ChorusSubscription<PubSub, Wire>>(with_json, std::move(callback),
                                                                  participant->find_type(t->get_type_name()).get());
    // Learners publish their task's topics in the task's partition (chorus/dds/bus.hpp).
    namespace topics = chorus::dds::topics;
    fdds::Subscriber* in =
        name == topics::kParams || name == topics::kLearnerStatus ? task_subscriber : system_subscriber;
    sub->reader = in->create_datareader_with_profile(t, reader_profile(name), sub.get(),
                                                     fdds::StatusMask::data_available());
    if (!sub->reader)
      throw std::runtime_error(std::string("cannot create a reader of ") + name + " with profile " +
                               reader_profile(name) + " (is it in the profiles file?)");
    subscriptions.push_back(std::move(sub));
  }

  template <class PubSub>
  fdds::Topic* statistics_topic(const std::string& short_name, const char* original_type) {
    fdds::TypeSupport type(new PubSub());
    type->setName(original_type);  // match the statistics writers' type name
    return topic(kStatisticsPrefix + short_name, type);
  }

  void add_statistics_reader(fdds::Topic* t, std::unique_ptr<SubscriptionBase> sub) {
    sub->reader = subscriber->create_datareader(t, eprosima::fastdds::statistics::dds::STATISTICS_DATAREADER_QOS,
                                                sub.get(), fdds::StatusMask::data_available());
    if (!sub->reader) throw std::runtime_error("cannot create a reader of " + t->get_name());
    subscriptions.push_back(std::move(sub));
  }

  template <class PubSub, class Wire>
  void subscribe_stats(const std::string& short_name, const char* original_type, StatisticsCallback callback) {
    fdds::Topic* t = statistics_topic<PubSub>(short_name, original_type);
    add_statistics_reader(t, std::make_unique<StatisticsSubscription<PubSub, Wire>>(short_name, std::move(callback)));
  }

  void on_physical_data(const stats::PhysicalData& data) {
    const std::string key = stats_prefix_text(data.participant_guid());
    std::lock_guard<std::mutex> lock(mutex);
    physical[key] = {data.host(), data.user(), data.process()};
    if (auto it = participant_index.find(key); it != participant_index.end()) {
      participant_list[it->second].host = data.host();
      participant_list[it->second].user = data.user();
    }
  }
};

DomainObserver::DomainObserver(const Options& options) : impl_(std::make_unique<Impl>()) {
  if (options.domain < 0 || options.domain > chorus::dds::kMaxDomainId)
    throw std::runtime_error("domain id " + std::to_string(options.domain) + " out of range [0, " +
                             std::to_string(chorus::dds::kMaxDomainId) + "]");
  ::unsetenv("FASTDDS_STATISTICS");  // the monitor only reads; it publishes no statistics
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  chorus::dds::load_profiles(options.profiles_file);
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options.participant_profile, qos) != ReturnCode_t::RETCODE_OK)
    throw std::runtime_error("no participant profile '" + options.participant_profile + "' in '" +
                             options.profiles_file + "'");
  qos.name(options.name);
  // A discovery-server CLIENT only hears of the endpoints it matches; a SUPER_CLIENT hears of all.
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  if (discovery.discoveryProtocol == rtps::DiscoveryProtocol_t::CLIENT)
    discovery.discoveryProtocol = rtps::DiscoveryProtocol_t::SUPER_CLIENT;
  auto& properties = qos.properties().properties();
  properties.erase(std::remove_if(properties.begin(), properties.end(),
                                  [](const auto& p) { return p.name() == "fastdds.statistics"; }),
                   properties.end());
  impl_->participant = factory->create_participant(static_cast<fdds::DomainId_t>(options.domain), qos, impl_.get(),
                                                   fdds::StatusMask::none());
  if (!impl_->participant)
    throw std::runtime_error("cannot create a participant on domain " + std::to_string(options.domain));
  impl_->learn_own_prefix(impl_->participant);
  impl_->subscriber = impl_->participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::SubscriberQos task_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  task_qos.partition().push_back(chorus::dds::all_tasks_partition(options.system).c_str());
  impl_->task_subscriber = impl_->participant->create_subscriber(task_qos);
  impl_->system_subscriber = impl_->subscriber;
  if (const std::string partition = chorus::dds::system_partition(options.system); !partition.empty()) {
    fdds::SubscriberQos system_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    system_qos.partition().push_back(partition.c_str());
    impl_->system_subscriber = impl_->participant->create_subscriber(system_qos);
  }
  if (!impl_->subscriber || !impl_->task_subscriber || !impl_->system_subscriber)
    throw std::runtime_error("cannot create a subscriber");
  Impl* impl = impl_.get();
  fdds::Topic* physical = impl_->statistics_topic<stats::PhysicalDataPubSubType>(
      "physical_data", "eprosima::fastdds::statistics::PhysicalData");
  impl_->add_statistics_reader(physical, std::make_unique<PhysicalDataSubscription>(
                                             [impl](const stats::PhysicalData& data) { impl->on_physical_data(data); }));
}

DomainObserver::~DomainObserver() { close(); }

void DomainObserver::close() {
  if (!impl_->participant) return;
  impl_->participant->set_listener(nullptr);
  impl_->participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
  impl_->participant = nullptr;
  impl_->subscriptions.clear();
}

std::vector<ParticipantInfo> DomainObserver::participants() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->participant_list;
}

std::vector<EndpointInfo> DomainObserver::endpoints() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->endpoint_list;
}

bool DomainObserver::find_participant(const std::string& guid, ParticipantInfo& out) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  auto it = impl_->participant_index.find(guid);
  if (it == impl_->participant_index.end()) return false;
  out = impl_->participant_list[it->second];
  return true;
}

void DomainObserver::subscribe(const std::string& topic, bool with_json, SampleCallback callback) {
  namespace t = chorus::dds::topics;
  namespace w = chorus::wire;
  std::lock_guard<std::mutex> lock(impl_->subscribe_mutex);
  if (topic == t::kEnvSpec)
    impl_->subscribe_chorus<w::EnvSpecPubSubType, w::EnvSpec>(topic, with_json, std::move(callback));
  else if (topic == t::kTransitions)
    impl_->subscribe_chorus<w::TransitionBatchPubSubType, w::TransitionBatch>(topic, with_json, std::move(callback));
  else if (topic == t::kEndOfStream)
    impl_->subscribe_chorus<w::EndOfStreamPubSubType, w::EndOfStream>(topic, with_json, std::move(callback));
  else if (topic == t::kParams)
    impl_->subscribe_chorus<w::PolicyParamsPubSubType, w::PolicyParams>(topic, with_json, std::move(callback));
  else if (topic == t::kLearnerStatus)
    impl_->subscribe_chorus<w::LearnerStatusPubSubType, w::LearnerStatus>(topic, with_json, std::move(callback));
  else if (topic == t::kActorStatus)
    impl_->subscribe_chorus<w::ActorStatusPubSubType, w::ActorStatus>(topic, with_json, std::move(callback));
  else if (topic == t::kRecorderStatus)
    impl_->subscribe_chorus<w::RecorderStatusPubSubType, w::RecorderStatus>(topic, with_json, std::move(callback));
  else
    throw std::runtime_error("not a chorus topic: " + topic);
}

void DomainObserver::subscribe_statistics(const std::vector<std::string>& short_names, StatisticsCallback callback) {
  std::lock_guard<std::mutex> lock(impl_->subscribe_mutex);
  for (const auto& name : short_names) {
    if (name == "history2history_latency")
      impl_->subscribe_stats<stats::WriterReaderDataPubSubType, stats::WriterReaderData>(
          name, "eprosima::fastdds::statistics::WriterReaderData", callback);
    else if (name == "network_latency")
      impl_->subscribe_stats<stats::Locator2LocatorDataPubSubType, stats::Locator2LocatorData>(
          name, "eprosima::fastdds::statistics::Locator2LocatorData", callback);
    else if (name == "publication_throughput" || name == "subscription_throughput")
      impl_->subscribe_stats<stats::EntityDataPubSubType, stats::EntityData>(
          name, "eprosima::fastdds::statistics::EntityData", callback);
    else if (name == "rtps_sent" || name == "rtps_lost")
      impl_->subscribe_stats<stats::Entity2LocatorTrafficPubSubType, stats::Entity2LocatorTraffic>(
          name, "eprosima::fastdds::statistics::Entity2LocatorTraffic", callback);
    else if (name == "resent_datas" || name == "heartbeat_count" || name == "acknack_count" ||
             name == "nackfrag_count" || name == "gap_count" || name == "data_count" || name == "pdp_packets" ||
             name == "edp_packets")
      impl_->subscribe_stats<stats::EntityCountPubSubType, stats::EntityCount>(
          name, "eprosima::fastdds::statistics::EntityCount", callback);
    else if (name == "discovered_entity")
      impl_->subscribe_stats<stats::DiscoveryTimePubSubType, stats::DiscoveryTime>(
          name, "eprosima::fastdds::statistics::DiscoveryTime", callback);
    else if (name == "sample_datas")
      impl_->subscribe_stats<stats::SampleIdentityCountPubSubType, stats::SampleIdentityCount>(
          name, "eprosima::fastdds::statistics::SampleIdentityCount", callback);
    else
      throw std::runtime_error("not a Fast DDS statistics topic: " + name);
  }
}

}  // namespace chorus::monitor
