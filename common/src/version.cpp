// The version texts (chorus/version.hpp); build_version() itself is generated.
#include "chorus/version.hpp"

namespace chorus {

std::string version_id() { return build_version().chorus + "+" + build_version().revision; }

std::string version_text(const std::string& program) {
  const BuildVersion& v = build_version();
  return program + " chorus " + v.chorus + " (git " + v.revision + "), Fast DDS " + v.fastdds;
}

nlohmann::json version_json() {
  const BuildVersion& v = build_version();
  return {{"chorus", v.chorus}, {"revision", v.revision}, {"fastdds", v.fastdds}};
}

}  // namespace chorus
