// The data-directory lookup (chorus/data_dir.hpp).
#include "chorus/data_dir.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "chorus/environment.hpp"

namespace chorus {
namespace fs = std::filesystem;
namespace {

/// The shared object holding this code when it is not the executable (the Python module).
std::optional<fs::path> shared_object_path(const fs::path& exe) {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&data_dir_candidates), &info) == 0 || info.dli_fname == nullptr ||
      *info.dli_fname == '\0')
    return std::nullopt;
  std::error_code ec;
  const fs::path object = fs::canonical(info.dli_fname, ec);
  if (ec || object == exe) return std::nullopt;
  return object;
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

}  // namespace

std::string executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : exe.parent_path().string();
}

std::vector<std::string> data_dir_candidates() {
  if (const char* env = std::getenv("CHORUS_DATA_DIR"); env != nullptr && *env != '\0') return {env};
  std::vector<std::string> out;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back((fs::path(executable_dir()).parent_path() / "share" / "chorus").string());
  if (const auto object = shared_object_path(ec ? fs::path() : exe)) {
    fs::path up = object->parent_path();
    for (int level = 0; level < 4 && up != up.parent_path(); ++level) {
      up = up.parent_path();
      out.push_back((up / "share" / "chorus").string());
    }
  }
  return out;
}

std::optional<std::string> find_data_file(const std::string& relative) {
  std::error_code ec;
  for (const std::string& dir : data_dir_candidates()) {
    const fs::path path = fs::path(dir) / relative;
    if (fs::exists(path, ec)) return path.string();
  }
  return std::nullopt;
}

std::optional<std::string> find_data_dir() {
  std::error_code ec;
  for (const std::string& dir : data_dir_candidates())
    if (fs::is_directory(dir, ec)) return dir;
  return std::nullopt;
}

std::string data_file(const std::string& relative) {
  if (auto found = find_data_file(relative)) return *found;
  std::vector<std::string> looked;
  for (const std::string& dir : data_dir_candidates()) looked.push_back((fs::path(dir) / relative).string());
  const bool overridden = std::getenv("CHORUS_DATA_DIR") != nullptr && *std::getenv("CHORUS_DATA_DIR") != '\0';
  throw InputError("chorus data file '" + relative + "' not found; looked at " +
                   (looked.empty() ? std::string("no place (the executable's location is unknown)") : joined(looked)) +
                   (overridden ? " (from CHORUS_DATA_DIR)" : " (set CHORUS_DATA_DIR to the directory holding envs/ and qos/)"));
}

void check_profiles_file(const std::string& flag, const std::string& path) {
  if (path.empty()) data_file(kDefaultProfilesFile);  // throws, naming every place looked
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(flag + " '" + path + "' is not a readable file");
}

}  // namespace chorus
