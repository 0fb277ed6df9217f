// The data-directory lookup (chorus/data_dir.hpp) and the version texts (chorus/version.hpp).
#include <catch2/catch.hpp>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "chorus/data_dir.hpp"
#include "chorus/environment.hpp"
#include "chorus/version.hpp"

namespace fs = std::filesystem;
using namespace chorus;

namespace {

/// Sets CHORUS_DATA_DIR for one scope and restores what was there before.
struct DataDirOverride {
  std::string before;
  bool had = false;
  explicit DataDirOverride(const std::string& value) {
    if (const char* old = std::getenv("CHORUS_DATA_DIR")) had = true, before = old;
    ::setenv("CHORUS_DATA_DIR", value.c_str(), 1);
  }
  ~DataDirOverride() { had ? ::setenv("CHORUS_DATA_DIR", before.c_str(), 1) : ::unsetenv("CHORUS_DATA_DIR"); }
};

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("chorus-data-test-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir / "envs");
  return dir;
}

}  // namespace

TEST_CASE("data files are found beside the executable: build/share/chorus", "[data_dir]") {
  ::unsetenv("CHORUS_DATA_DIR");
  const auto candidates = data_dir_candidates();
  REQUIRE(!candidates.empty());
  CHECK(candidates.front() == (fs::path(executable_dir()).parent_path() / "share" / "chorus").string());
  const std::string maze = data_file("envs/kimura24.maze");
  CHECK(fs::equivalent(maze, fs::path(CHORUS_SOURCE_DIR) / "deploy" / "envs" / "kimura24.maze"));
}

TEST_CASE("CHORUS_DATA_DIR overrides the lookup and is the only place looked", "[data_dir]") {
  const fs::path dir = temp_dir("override");
  std::ofstream(dir / "envs" / "kimura24.maze") << "#\n";
  DataDirOverride override_dir(dir.string());
  CHECK(data_dir_candidates() == std::vector<std::string>{dir.string()});
  CHECK(data_file("envs/kimura24.maze") == (dir / "envs" / "kimura24.maze").string());
  CHECK(find_data_dir() == dir.string());
  CHECK_FALSE(find_data_file("qos/chorus-shm-udp.xml").has_value());
  fs::remove_all(dir);
}

TEST_CASE("a missing data file is an InputError naming every place looked", "[data_dir]") {
  ::unsetenv("CHORUS_DATA_DIR");
  try {
    data_file("envs/no-such.maze");
    FAIL("no error");
  } catch (const InputError& e) {
    const std::string what = e.what();
    for (const std::string& dir : data_dir_candidates())
      CHECK(what.find((fs::path(dir) / "envs/no-such.maze").string()) != std::string::npos);
    CHECK(what.find("CHORUS_DATA_DIR") != std::string::npos);
  }
  const fs::path dir = temp_dir("empty");
  DataDirOverride override_dir(dir.string());
  CHECK_THROWS_WITH(check_profiles_file("--profiles", ""),
                    Catch::Contains((dir / kDefaultProfilesFile).string()) && Catch::Contains("from CHORUS_DATA_DIR"));
  CHECK_THROWS_WITH(check_profiles_file("--profiles", (dir / "envs").string()), Catch::Contains("is not a readable file"));
  fs::remove_all(dir);
}

TEST_CASE("version texts carry the chorus version, the revision and the Fast DDS version", "[version]") {
  const BuildVersion& v = build_version();
  CHECK(!v.chorus.empty());
  CHECK(!v.revision.empty());
  CHECK(version_id() == v.chorus + "+" + v.revision);
  CHECK(version_text("prog") == "prog chorus " + v.chorus + " (git " + v.revision + "), Fast DDS " + v.fastdds);
  CHECK(version_json() == nlohmann::json{{"chorus", v.chorus}, {"revision", v.revision}, {"fastdds", v.fastdds}});
}
