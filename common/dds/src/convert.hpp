#pragma once
// Core <-> wire conversion (internal to chorus_dds: the generated types stay inside).
#include "chorus.h"
#include "chorus_bounded.h"
#include "chorus/dds/messages.hpp"
#include "chorus/transition.hpp"

namespace chorus::dds {

void to_wire(const EnvSpecMsg& in, wire::EnvSpec& out);
void from_wire(const wire::EnvSpec& in, EnvSpecMsg& out);
void to_wire(const TransitionBatch& in, wire::TransitionBatch& out);
void to_wire(const TransitionBatch& in, wire::bounded::TransitionBatch& out);
void from_wire(const wire::TransitionBatch& in, TransitionBatch& out);
void to_wire(const EndOfStreamMsg& in, wire::EndOfStream& out);
void from_wire(const wire::EndOfStream& in, EndOfStreamMsg& out);
void to_wire(const PolicyParamsMsg& in, wire::PolicyParams& out);
void from_wire(const wire::PolicyParams& in, PolicyParamsMsg& out);
void to_wire(const LearnerStatusMsg& in, wire::LearnerStatus& out);
void from_wire(const wire::LearnerStatus& in, LearnerStatusMsg& out);
void to_wire(const ActorStatusMsg& in, wire::ActorStatus& out);
void from_wire(const wire::ActorStatus& in, ActorStatusMsg& out);
void to_wire(const RecorderStatusMsg& in, wire::RecorderStatus& out);
void from_wire(const wire::RecorderStatus& in, RecorderStatusMsg& out);

}  // namespace chorus::dds
