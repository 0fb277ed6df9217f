#pragma once
// What this build is: the chorus version, the git revision it was built from and the Fast DDS
// version it was built against. --version prints it, every result file records it
// (version_json), status messages carry version_id() and chorus-monitor compares them.
#include <nlohmann/json.hpp>
#include <string>

namespace chorus {

/// The version of this build (generated at build time by cmake/ChorusVersion.cmake).
struct BuildVersion {
  std::string chorus;    ///< project version, e.g. "0.1.0"
  std::string revision;  ///< `git describe --always --dirty` of the checkout built, or "unknown"
  std::string fastdds;   ///< Fast DDS version built against (common/dds), "none" without it
};

/// This build's version.
const BuildVersion& build_version();

/// "VERSION+REVISION" (e.g. "0.1.0+ae50f14c2d1b"): what a process announces in its status
/// messages; two processes with different ids are different builds.
std::string version_id();

/// The --version text of `program`: "PROGRAM chorus VERSION (git REVISION), Fast DDS V".
std::string version_text(const std::string& program);

/// {"chorus": ..., "revision": ..., "fastdds": ...}: the "chorus_version" entry of every result file.
nlohmann::json version_json();

}  // namespace chorus
