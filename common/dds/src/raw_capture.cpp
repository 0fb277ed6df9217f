#include "chorus/dds/raw_capture.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <cstring>

#include "chorus/environment.hpp"
#include "chorusPubSubTypes.h"
#include "convert.hpp"
#include "participant_factory.hpp"

namespace chorus::dds {
namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

/// Type support that copies the serialized payload in and out; name, size bound and key of
/// the generated type `PubSub` (keys are computed by decoding with it: keyed topics are rare).
template <class PubSub>
class RawType final : public fdds::TopicDataType {
 public:
  RawType() {
    setName(real_.getName());
    m_typeSize = real_.m_typeSize;
    m_isGetKeyDefined = real_.m_isGetKeyDefined;
  }
  bool serialize(void* data, rtps::SerializedPayload_t* payload) override {
    const auto& bytes = static_cast<RawSample*>(data)->payload;
    if (bytes.size() > payload->max_size) return false;
    std::memcpy(payload->data, bytes.data(), bytes.size());
    payload->length = static_cast<std::uint32_t>(bytes.size());
    return true;
  }
  bool deserialize(rtps::SerializedPayload_t* payload, void* data) override {
    static_cast<RawSample*>(data)->payload.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->payload.size()); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void* data, rtps::InstanceHandle_t* handle, bool force_md5) override {
    if (!m_isGetKeyDefined) return false;
    const auto& bytes = static_cast<RawSample*>(data)->payload;
    rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
    std::memcpy(payload.data, bytes.data(), bytes.size());
    payload.length = static_cast<std::uint32_t>(bytes.size());
    typename PubSub::type wire;
    return real_.deserialize(&payload, &wire) && real_.getKey(&wire, handle, force_md5);
  }

 private:
  PubSub real_;
};

template <class PubSub>
fdds::TypeSupport raw_type() {
  return fdds::TypeSupport(new RawType<PubSub>());
}

fdds::TypeSupport type_of(std::size_t topic) {
  switch (topic) {
    case 0: return raw_type<wire::EnvSpecPubSubType>();
    case 1: return raw_type<wire::TransitionBatchPubSubType>();
    case 2: return raw_type<wire::EndOfStreamPubSubType>();
    case 3: return raw_type<wire::PolicyParamsPubSubType>();
    case 4: return raw_type<wire::LearnerStatusPubSubType>();
    default: return raw_type<wire::ActorStatusPubSubType>();
  }
}

const char* reader_profile(std::size_t topic, FlowMode flow) {
  switch (topic) {
    case 1: return flow == FlowMode::kLossless ? "chorus.transitions.lossless.reader" : "chorus.transitions.realtime.reader";
    case 3: return "chorus.params.reader";
    case 4:
    case 5: return "chorus.status.reader";
    default: return "chorus.latched.reader";
  }
}

class MatchListener final : public fdds::DataReaderListener {
 public:
  explicit MatchListener(Notifier* notifier) : notifier_(notifier) {}
  void on_data_available(fdds::DataReader*) override {
    if (notifier_) notifier_->notify();
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& info) override {
    matched.store(info.current_count);
    if (notifier_) notifier_->notify();
  }
  std::atomic<int> matched{0};

 private:
  Notifier* notifier_;
};

}  // namespace

const std::vector<CapturedTopic>& captured_topics() {
  static const std::vector<CapturedTopic> list = {
      {topics::kEnvSpec, "chorus::wire::EnvSpec"},           {topics::kTransitions, "chorus::wire::TransitionBatch"},
      {topics::kEndOfStream, "chorus::wire::EndOfStream"},   {topics::kParams, "chorus::wire::PolicyParams"},
      {topics::kLearnerStatus, "chorus::wire::LearnerStatus"}, {topics::kActorStatus, "chorus::wire::ActorStatus"},
  };
  return list;
}

std::size_t captured_topic_index(const std::string& name) {
  const auto& list = captured_topics();
  for (std::size_t i = 0; i < list.size(); ++i)
    if (list[i].name == name) return i;
  throw InputError("unknown chorus topic '" + name + "'");
}

struct RawCapture::Impl {
  struct Endpoint {
    fdds::Subscriber* subscriber = nullptr;
    fdds::DataReader* reader = nullptr;
    std::unique_ptr<MatchListener> listener;
  };
  fdds::DomainParticipant* participant = nullptr;
  std::vector<Endpoint> endpoints = std::vector<Endpoint>(captured_topics().size());
  fdds::SampleInfo info;
  std::string system;  ///< ParticipantConfig::system: whose partitions are captured
  fdds::DataWriter* status_writer = nullptr;  ///< chorus/recorder_status, made by publish_status()
  wire::RecorderStatus status_sample;
};

RawCapture::RawCapture(const ParticipantConfig& config) : impl_(std::make_unique<Impl>()) {
  std::string security_dir;
  impl_->participant = create_domain_participant(config, security_dir);
  impl_->system = config.system;
}

RawCapture::~RawCapture() {
  if (!impl_->participant) return;
  impl_->participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
}

void RawCapture::subscribe(std::size_t topic, FlowMode flow, Notifier* notifier) {
  Impl::Endpoint& endpoint = impl_->endpoints.at(topic);
  if (endpoint.reader) return;
  const std::string& name = captured_topics()[topic].name;
  fdds::TypeSupport type = type_of(topic);
  if (type.register_type(impl_->participant) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot register the type of topic " + name);
  fdds::Topic* t = impl_->participant->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw DdsError("cannot create topic " + name);
  fdds::SubscriberQos sub_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  const std::string partition =
      topic == 3 || topic == 4 ? all_tasks_partition(impl_->system) : system_partition(impl_->system);
  if (!partition.empty()) sub_qos.partition().push_back(partition.c_str());
  endpoint.subscriber = impl_->participant->create_subscriber(sub_qos);
  if (!endpoint.subscriber) throw DdsError("cannot create a subscriber for " + name);
  endpoint.listener = std::make_unique<MatchListener>(notifier);
  endpoint.reader = endpoint.subscriber->create_datareader_with_profile(
      t, reader_profile(topic, flow), endpoint.listener.get(),
      fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched());
  if (!endpoint.reader)
    throw DdsError("cannot create a reader of " + name + " with profile '" + reader_profile(topic, flow) +
                   "' (is it in the profiles file?)");
}

bool RawCapture::take(std::size_t topic, RawSample& out) {
  fdds::DataReader* reader = impl_->endpoints.at(topic).reader;
  if (!reader) return false;
  while (reader->take_next_sample(&out, &impl_->info) == ReturnCode_t::RETCODE_OK) {
    if (!impl_->info.valid_data) continue;
    out.source_time_ns = impl_->info.source_timestamp.to_ns();
    return true;
  }
  return false;
}

int RawCapture::matched(std::size_t topic) const {
  const auto& endpoint = impl_->endpoints.at(topic);
  return endpoint.listener ? endpoint.listener->matched.load() : 0;
}

bool RawCapture::publish_status(const RecorderStatusMsg& status) {
  if (!impl_->status_writer) {
    fdds::TypeSupport type(new wire::RecorderStatusPubSubType());
    if (type.register_type(impl_->participant) != ReturnCode_t::RETCODE_OK)
      throw DdsError(std::string("cannot register the type of topic ") + topics::kRecorderStatus);
    fdds::Topic* topic = impl_->participant->create_topic(topics::kRecorderStatus, type.get_type_name(),
                                                          fdds::TOPIC_QOS_DEFAULT);
    fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
    const std::string partition = system_partition(impl_->system);
    if (!partition.empty()) qos.partition().push_back(partition.c_str());
    fdds::Publisher* publisher = topic ? impl_->participant->create_publisher(qos) : nullptr;
    if (publisher) impl_->status_writer = publisher->create_datawriter_with_profile(topic, "chorus.status.writer");
    if (!impl_->status_writer)
      throw DdsError(std::string("cannot create a writer of ") + topics::kRecorderStatus +
                     " with profile 'chorus.status.writer' (is it in the profiles file, and do the permissions allow it?)");
  }
  to_wire(status, impl_->status_sample);
  return impl_->status_writer->write(&impl_->status_sample);
}

}  // namespace chorus::dds
