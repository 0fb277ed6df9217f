#pragma once
// Capture of the chorus topics as the wire carries them: each sample's serialized payload
// (RTPS encapsulation header + XCDR1 body), untouched (chorus-record writes it to MCAP).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "chorus/dds/bus.hpp"

namespace chorus::dds {

/// One chorus topic as the capture sees it.
struct CapturedTopic {
  std::string name;       ///< e.g. "chorus/transitions"
  std::string type_name;  ///< the IDL type, e.g. "chorus::wire::TransitionBatch"
};

/// The topics a RawCapture can subscribe to, in wire-contract order (index = topic id).
const std::vector<CapturedTopic>& captured_topics();
/// Index of topic `name` in captured_topics(); throws InputError when unknown.
std::size_t captured_topic_index(const std::string& name);

/// One sample as it came off the wire.
struct RawSample {
  std::vector<unsigned char> payload;  ///< serialized payload, exactly as sent
  std::int64_t source_time_ns = 0;     ///< the writer's timestamp (ns since the Unix epoch)
};

/// A participant that subscribes to chorus topics with raw (byte-copying) type support and
/// the same reader profiles and partitions as the services: transitions with the reader of
/// the actor's flow mode (lossless: it holds the actor back like a learner does), params and
/// learner status through the wildcard of every task partition.
class RawCapture {
 public:
  /// Joins the domain; throws DdsError or InputError as Participant does.
  explicit RawCapture(const ParticipantConfig& config);
  ~RawCapture();
  RawCapture(const RawCapture&) = delete;
  RawCapture& operator=(const RawCapture&) = delete;

  /// Subscribes to topic `topic` (index into captured_topics()); `flow` picks the
  /// transitions reader profile; `notifier` is woken on data and matches.
  void subscribe(std::size_t topic, FlowMode flow, Notifier* notifier);
  /// Takes the next valid sample of `topic` into `out`; false when none is waiting.
  bool take(std::size_t topic, RawSample& out);
  /// Matched writers of `topic` (0 when not subscribed).
  int matched(std::size_t topic) const;
  /// Publishes the recorder's status on chorus/recorder_status (the writer is made on the
  /// first call, in the system's partition); false when the middleware refused the sample.
  bool publish_status(const RecorderStatusMsg& status);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace chorus::dds
