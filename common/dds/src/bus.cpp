#include "chorus/dds/bus.hpp"

#include <atomic>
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
#include <map>

#include "chorus/environment.hpp"
#include "chorusPubSubTypes.h"
#include "convert.hpp"

namespace chorus::dds {
namespace fdds = eprosima::fastdds::dds;

FlowMode parse_flow_mode(const std::string& text) {
  if (text == "lossless") return FlowMode::kLossless;
  if (text == "realtime") return FlowMode::kRealtime;
  throw InputError("unknown flow mode '" + text + "' (expected lossless or realtime)");
}

const char* to_string(FlowMode mode) { return mode == FlowMode::kLossless ? "lossless" : "realtime"; }

std::string default_profiles_file() { return std::string(CHORUS_SOURCE_DIR) + "/deploy/qos/chorus-shm-udp.xml"; }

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
  }
  std::atomic<int> matched{0};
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

  template <class Msg>
  void add_topic() {
    fdds::TypeSupport type(new typename WireOf<Msg>::PubSub());
    if (type.register_type(participant) != ReturnCode_t::RETCODE_OK)
      throw DdsError(std::string("cannot register the type of topic ") + WireOf<Msg>::topic);
    fdds::Topic* topic = participant->create_topic(WireOf<Msg>::topic, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!topic) throw DdsError(std::string("cannot create topic ") + WireOf<Msg>::topic);
    topics[WireOf<Msg>::topic] = topic;
  }

  template <class Msg>
  std::unique_ptr<typename Writer<Msg>::Impl> writer(const std::string& profile);
  template <class Msg>
  std::unique_ptr<typename Reader<Msg>::Impl> reader(const std::string& profile, Notifier* notifier);
};

template <class Msg>
struct Writer<Msg>::Impl {
  fdds::Publisher* publisher = nullptr;
  fdds::DataWriter* writer = nullptr;
  WriterListener listener;
  typename WireOf<Msg>::Wire sample;
  ~Impl() {
    if (writer) publisher->delete_datawriter(writer);
  }
};

template <class Msg>
struct Reader<Msg>::Impl {
  explicit Impl(Notifier* notifier) : listener(notifier) {}
  fdds::Subscriber* subscriber = nullptr;
  fdds::DataReader* reader = nullptr;
  ReaderListener listener;
  typename WireOf<Msg>::Wire sample;
  ~Impl() {
    if (reader) subscriber->delete_datareader(reader);
  }
};

template <class Msg>
std::unique_ptr<typename Writer<Msg>::Impl> Participant::Impl::writer(const std::string& profile) {
  auto impl = std::make_unique<typename Writer<Msg>::Impl>();
  impl->publisher = publisher;
  impl->writer = publisher->create_datawriter_with_profile(topics.at(WireOf<Msg>::topic), profile, &impl->listener,
                                                           fdds::StatusMask::publication_matched());
  if (!impl->writer)
    throw DdsError("cannot create a writer with profile '" + profile + "' (is it in the profiles file?)");
  return impl;
}

template <class Msg>
std::unique_ptr<typename Reader<Msg>::Impl> Participant::Impl::reader(const std::string& profile, Notifier* notifier) {
  auto impl = std::make_unique<typename Reader<Msg>::Impl>(notifier);
  impl->subscriber = subscriber;
  impl->reader = subscriber->create_datareader_with_profile(topics.at(WireOf<Msg>::topic), profile, &impl->listener,
                                                            fdds::StatusMask::data_available()
                                                                << fdds::StatusMask::subscription_matched());
  if (!impl->reader)
    throw DdsError("cannot create a reader with profile '" + profile + "' (is it in the profiles file?)");
  return impl;
}

template <class Msg>
Writer<Msg>::Writer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
template <class Msg>
Writer<Msg>::~Writer() = default;

template <class Msg>
bool Writer<Msg>::write(const Msg& msg) {
  to_wire(msg, impl_->sample);
  return impl_->writer->write(&impl_->sample);  // Fast DDS 2.x: bool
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
  if (impl_->reader->take_next_sample(&impl_->sample, &info) != ReturnCode_t::RETCODE_OK) return false;
  if (info.valid_data) from_wire(impl_->sample, msg);
  if (meta) {
    meta->publisher = hash_handle(info.publication_handle);
    meta->valid_data = info.valid_data;
    meta->alive = info.instance_state == fdds::ALIVE_INSTANCE_STATE;
  }
  return true;
}

template <class Msg>
int Reader<Msg>::matched() const {
  return impl_->listener.matched.load();
}

template <class Msg>
std::vector<std::uint64_t> Reader<Msg>::take_lost_publishers() {
  std::lock_guard<std::mutex> lock(impl_->listener.mutex);
  std::vector<std::uint64_t> lost;
  lost.swap(impl_->listener.lost);
  return lost;
}

Participant::Participant(const ParticipantConfig& config) : config_(config), impl_(std::make_unique<Impl>()) {
  if (config.domain < 0 || config.domain > kMaxDomainId)
    throw InputError("domain id " + std::to_string(config.domain) + " out of range [0, " +
                     std::to_string(kMaxDomainId) + "]");
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(config.profiles_file) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot load Fast DDS profiles file '" + config.profiles_file + "'");
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(config.participant_profile, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError("no participant profile '" + config.participant_profile + "' in '" + config.profiles_file + "'");
  qos.name(config.name);
  impl_->participant = factory->create_participant(static_cast<fdds::DomainId_t>(config.domain), qos);
  if (!impl_->participant) throw DdsError("cannot create a participant on domain " + std::to_string(config.domain));
  impl_->publisher = impl_->participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = impl_->participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!impl_->publisher || !impl_->subscriber) throw DdsError("cannot create a publisher/subscriber");
  impl_->add_topic<EnvSpecMsg>();
  impl_->add_topic<TransitionBatch>();
  impl_->add_topic<EndOfStreamMsg>();
  impl_->add_topic<PolicyParamsMsg>();
  impl_->add_topic<LearnerStatusMsg>();
  impl_->add_topic<ActorStatusMsg>();
}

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
std::unique_ptr<Writer<TransitionBatch>> Participant::transition_writer(FlowMode flow) {
  return std::unique_ptr<Writer<TransitionBatch>>(
      new Writer<TransitionBatch>(impl_->writer<TransitionBatch>(transitions_profile(flow, true))));
}
std::unique_ptr<Reader<TransitionBatch>> Participant::transition_reader(FlowMode flow, Notifier* notifier) {
  return std::unique_ptr<Reader<TransitionBatch>>(
      new Reader<TransitionBatch>(impl_->reader<TransitionBatch>(transitions_profile(flow, false), notifier)));
}
std::unique_ptr<Writer<EndOfStreamMsg>> Participant::end_of_stream_writer() {
  return std::unique_ptr<Writer<EndOfStreamMsg>>(
      new Writer<EndOfStreamMsg>(impl_->writer<EndOfStreamMsg>("chorus.latched.writer")));
}
std::unique_ptr<Reader<EndOfStreamMsg>> Participant::end_of_stream_reader(Notifier* notifier) {
  return std::unique_ptr<Reader<EndOfStreamMsg>>(
      new Reader<EndOfStreamMsg>(impl_->reader<EndOfStreamMsg>("chorus.latched.reader", notifier)));
}
std::unique_ptr<Writer<PolicyParamsMsg>> Participant::params_writer() {
  return std::unique_ptr<Writer<PolicyParamsMsg>>(
      new Writer<PolicyParamsMsg>(impl_->writer<PolicyParamsMsg>("chorus.params.writer")));
}
std::unique_ptr<Reader<PolicyParamsMsg>> Participant::params_reader(Notifier* notifier) {
  return std::unique_ptr<Reader<PolicyParamsMsg>>(
      new Reader<PolicyParamsMsg>(impl_->reader<PolicyParamsMsg>("chorus.params.reader", notifier)));
}
std::unique_ptr<Writer<LearnerStatusMsg>> Participant::learner_status_writer() {
  return std::unique_ptr<Writer<LearnerStatusMsg>>(
      new Writer<LearnerStatusMsg>(impl_->writer<LearnerStatusMsg>("chorus.status.writer")));
}
std::unique_ptr<Reader<LearnerStatusMsg>> Participant::learner_status_reader(Notifier* notifier) {
  return std::unique_ptr<Reader<LearnerStatusMsg>>(
      new Reader<LearnerStatusMsg>(impl_->reader<LearnerStatusMsg>("chorus.status.reader", notifier)));
}
std::unique_ptr<Writer<ActorStatusMsg>> Participant::actor_status_writer() {
  return std::unique_ptr<Writer<ActorStatusMsg>>(
      new Writer<ActorStatusMsg>(impl_->writer<ActorStatusMsg>("chorus.status.writer")));
}
std::unique_ptr<Reader<ActorStatusMsg>> Participant::actor_status_reader(Notifier* notifier) {
  return std::unique_ptr<Reader<ActorStatusMsg>>(
      new Reader<ActorStatusMsg>(impl_->reader<ActorStatusMsg>("chorus.status.reader", notifier)));
}

template class Writer<EnvSpecMsg>;
template class Writer<TransitionBatch>;
template class Writer<EndOfStreamMsg>;
template class Writer<PolicyParamsMsg>;
template class Writer<LearnerStatusMsg>;
template class Writer<ActorStatusMsg>;
template class Reader<EnvSpecMsg>;
template class Reader<TransitionBatch>;
template class Reader<EndOfStreamMsg>;
template class Reader<PolicyParamsMsg>;
template class Reader<LearnerStatusMsg>;
template class Reader<ActorStatusMsg>;

}  // namespace chorus::dds
