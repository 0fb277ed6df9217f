#pragma once
// The CDR encoding of the core twins, as the wire carries them (no DDS traffic; tests and
// tools use it to check the wire contract without including Fast DDS).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "chorus/dds/messages.hpp"
#include "chorus/transition.hpp"

namespace chorus::dds {

/// CDR bytes as a DataWriter would send them.
using CdrBytes = std::vector<unsigned char>;

/// `msg` converted to its wire type and serialized with the generated type support.
CdrBytes encode(const EnvSpecMsg& msg);
/// See encode(const EnvSpecMsg&).
CdrBytes encode(const TransitionBatch& msg);
/// `msg` serialized by the generated code of the bounded (data-sharing) TransitionBatch, derived
/// from the IDL with every sequence bounded: the same CDR bytes as encode() (bounded and
/// unbounded sequences encode alike), which integration.wire_roundtrip checks.
CdrBytes encode_bounded(const TransitionBatch& msg);
/// See encode(const EnvSpecMsg&).
CdrBytes encode(const EndOfStreamMsg& msg);
/// See encode(const EnvSpecMsg&).
CdrBytes encode(const PolicyParamsMsg& msg);
/// See encode(const EnvSpecMsg&).
CdrBytes encode(const LearnerStatusMsg& msg);
/// See encode(const EnvSpecMsg&).
CdrBytes encode(const ActorStatusMsg& msg);
/// See encode(const EnvSpecMsg&).
CdrBytes encode(const RecorderStatusMsg& msg);

/// Deserializes `bytes` into the wire type and converts it to `out`; throws DdsError when
/// they do not decode. An EnvSpec or TransitionBatch of an older build, which ends before the
/// raw signal fields, decodes with them empty.
void decode(const CdrBytes& bytes, EnvSpecMsg& out);
/// See decode(const CdrBytes&, EnvSpecMsg&).
void decode(const CdrBytes& bytes, TransitionBatch& out);
/// See decode(const CdrBytes&, EnvSpecMsg&).
void decode(const CdrBytes& bytes, EndOfStreamMsg& out);
/// decode(const CdrBytes&, TransitionBatch&) of `size` bytes at `data` (no copy into a CdrBytes).
void decode(const unsigned char* data, std::size_t size, TransitionBatch& out);
/// decode(data, size, out) without the raw signals, which are skipped on their CDR offset
/// rather than decoded (a learner without --reward has no use for them): `out.signals` is
/// empty and `out.num_signals` 0. Every other field as decode() gives it.
void decode_without_signals(const unsigned char* data, std::size_t size, TransitionBatch& out);
/// See decode(const CdrBytes&, EnvSpecMsg&).
void decode(const CdrBytes& bytes, PolicyParamsMsg& out);
/// See decode(const CdrBytes&, EnvSpecMsg&).
void decode(const CdrBytes& bytes, LearnerStatusMsg& out);
/// See decode(const CdrBytes&, EnvSpecMsg&).
void decode(const CdrBytes& bytes, ActorStatusMsg& out);
/// See decode(const CdrBytes&, EnvSpecMsg&).
void decode(const CdrBytes& bytes, RecorderStatusMsg& out);

}  // namespace chorus::dds
