#pragma once
// The one rule by which chorus finds its data directory (envs/, qos/, launch/): installed
// binaries look beside their own location, the build tree finds build/share/chorus (links into
// the checkout), and CHORUS_DATA_DIR overrides both. No source path is compiled in.
#include <optional>
#include <string>
#include <vector>

namespace chorus {

/// The Fast DDS profiles the services use by default, relative to the data directory.
inline constexpr const char* kDefaultProfilesFile = "qos/chorus-shm-udp.xml";

/// The directory of the running executable (/proc/self/exe), "." when unknown.
std::string executable_dir();

/// The directories that may be the data directory, in the order chorus tries them:
/// $CHORUS_DATA_DIR alone when it is set; otherwise <executable's dir>/../share/chorus and,
/// when this code runs inside a shared object (the Python module), share/chorus in each of the
/// four directories above that object's directory.
std::vector<std::string> data_dir_candidates();

/// The path of data file `relative` (e.g. "envs/kimura24.maze") in the first candidate
/// directory that holds it, or nullopt when none does.
std::optional<std::string> find_data_file(const std::string& relative);

/// The first candidate that is a directory, or nullopt when none is.
std::optional<std::string> find_data_dir();

/// find_data_file(relative), or throws InputError naming every place chorus looked.
std::string data_file(const std::string& relative);

/// Throws InputError unless `path` (the value of `flag`, a Fast DDS profiles file) is a
/// readable file; an empty path means the default was not found, and the error then names every
/// place chorus looked for kDefaultProfilesFile.
void check_profiles_file(const std::string& flag, const std::string& path);

}  // namespace chorus
