#pragma once
// Private to common/dds: the one way a chorus process joins a domain.
#include <fastdds/dds/domain/DomainParticipant.hpp>

#include <string>

#include "chorus/dds/bus.hpp"

namespace chorus::dds {

/// A participant made as `config` says: domain checked, profiles file loaded, participant
/// profile applied, named. `security_dir` is set to the directory of the DDS-Security
/// permissions document when the profile is secure (else left empty). Throws InputError for a
/// domain out of range and DdsError (naming the security identity and how to check it, when
/// secure) when Fast DDS refuses.
eprosima::fastdds::dds::DomainParticipant* create_domain_participant(const ParticipantConfig& config,
                                                                      std::string& security_dir);

}  // namespace chorus::dds
