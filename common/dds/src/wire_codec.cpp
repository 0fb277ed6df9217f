#include "chorus/dds/wire_codec.hpp"

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstring>

#include "chorus/dds/cdr_peek.hpp"
#include "chorus/dds/bus.hpp"
#include "chorusPubSubTypes.h"
#include "chorus_boundedPubSubTypes.h"
#include "convert.hpp"

namespace chorus::dds {
namespace {

template <class PubSub, class Wire, class Msg>
CdrBytes encode_as(const Msg& msg) {
  Wire wire;
  to_wire(msg, wire);
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&wire)());
  if (!type.serialize(&wire, &payload)) throw DdsError(std::string("cannot serialize a ") + type.getName());
  return CdrBytes(payload.data, payload.data + payload.length);
}

/// Zero bytes appended to a payload that ends before the type's last fields: an older build's
/// EnvSpec or TransitionBatch, which lacks the trailing sequence (signal names, signals). They
/// read as alignment padding and an empty sequence (idl/chorus.idl: fields are only appended).
constexpr std::size_t kOlderTail = 8;

/// Deserializes through buffers kept per thread (a replay decodes millions of samples: their
/// capacity is reused rather than allocated again for each). With `cut` < size only the bytes
/// before `cut` are read, followed by an empty sequence (4 zero bytes): `cut` is where the
/// last field, a sequence, begins (batch_signals_offset), which is then read as empty.
template <class PubSub, class Wire, class Msg>
void decode_as(const unsigned char* data, std::size_t size, Msg& out, bool older_tail = false,
               std::size_t cut = SIZE_MAX) {
  thread_local PubSub type;
  thread_local eprosima::fastrtps::rtps::SerializedPayload_t payload;
  thread_local Wire wire;
  if (payload.max_size < size + kOlderTail) payload.reserve(static_cast<std::uint32_t>(size + kOlderTail));
  if (cut < size) {
    std::memcpy(payload.data, data, cut);
    std::memset(payload.data + cut, 0, 4);
    size = cut + 4;
  } else if (size > 0) {
    std::memcpy(payload.data, data, size);
  }
  payload.length = static_cast<std::uint32_t>(size);
  payload.pos = 0;
  if (!type.deserialize(&payload, &wire)) {
    if (!older_tail) throw DdsError(std::string("cannot deserialize a ") + type.getName());
    std::memset(payload.data + size, 0, kOlderTail);  // an older build's sample: the tail is empty
    payload.length = static_cast<std::uint32_t>(size + kOlderTail);
    payload.pos = 0;
    if (!type.deserialize(&payload, &wire)) throw DdsError(std::string("cannot deserialize a ") + type.getName());
  }
  from_wire(wire, out);
}

template <class PubSub, class Wire, class Msg>
void decode_as(const CdrBytes& bytes, Msg& out, bool older_tail = false) {
  decode_as<PubSub, Wire>(bytes.data(), bytes.size(), out, older_tail);
}

}  // namespace

CdrBytes encode(const EnvSpecMsg& msg) { return encode_as<wire::EnvSpecPubSubType, wire::EnvSpec>(msg); }
CdrBytes encode(const TransitionBatch& msg) {
  return encode_as<wire::TransitionBatchPubSubType, wire::TransitionBatch>(msg);
}
CdrBytes encode_bounded(const TransitionBatch& msg) {
  return encode_as<wire::bounded::TransitionBatchPubSubType, wire::bounded::TransitionBatch>(msg);
}
CdrBytes encode(const EndOfStreamMsg& msg) { return encode_as<wire::EndOfStreamPubSubType, wire::EndOfStream>(msg); }
CdrBytes encode(const PolicyParamsMsg& msg) {
  return encode_as<wire::PolicyParamsPubSubType, wire::PolicyParams>(msg);
}
CdrBytes encode(const LearnerStatusMsg& msg) {
  return encode_as<wire::LearnerStatusPubSubType, wire::LearnerStatus>(msg);
}
CdrBytes encode(const ActorStatusMsg& msg) { return encode_as<wire::ActorStatusPubSubType, wire::ActorStatus>(msg); }
CdrBytes encode(const RecorderStatusMsg& msg) {
  return encode_as<wire::RecorderStatusPubSubType, wire::RecorderStatus>(msg);
}

void decode(const CdrBytes& bytes, EnvSpecMsg& out) {
  decode_as<wire::EnvSpecPubSubType, wire::EnvSpec>(bytes, out, true);
}
void decode(const unsigned char* data, std::size_t size, TransitionBatch& out) {
  decode_as<wire::TransitionBatchPubSubType, wire::TransitionBatch>(data, size, out, true);
}
void decode_without_signals(const unsigned char* data, std::size_t size, TransitionBatch& out) {
  const std::optional<std::size_t> signals = batch_signals_offset(data, size);
  decode_as<wire::TransitionBatchPubSubType, wire::TransitionBatch>(data, size, out, true, signals ? *signals : SIZE_MAX);
}
void decode(const CdrBytes& bytes, TransitionBatch& out) {
  decode_as<wire::TransitionBatchPubSubType, wire::TransitionBatch>(bytes, out, true);
}
void decode(const CdrBytes& bytes, EndOfStreamMsg& out) {
  decode_as<wire::EndOfStreamPubSubType, wire::EndOfStream>(bytes, out);
}
void decode(const CdrBytes& bytes, PolicyParamsMsg& out) {
  decode_as<wire::PolicyParamsPubSubType, wire::PolicyParams>(bytes, out);
}
void decode(const CdrBytes& bytes, LearnerStatusMsg& out) {
  decode_as<wire::LearnerStatusPubSubType, wire::LearnerStatus>(bytes, out);
}
void decode(const CdrBytes& bytes, ActorStatusMsg& out) {
  decode_as<wire::ActorStatusPubSubType, wire::ActorStatus>(bytes, out);
}
void decode(const CdrBytes& bytes, RecorderStatusMsg& out) {
  decode_as<wire::RecorderStatusPubSubType, wire::RecorderStatus>(bytes, out);
}

}  // namespace chorus::dds
