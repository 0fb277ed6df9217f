// build_version().fastdds (CMake's find_package) equals the Fast DDS headers' version (common/dds).
#include <catch2/catch.hpp>

#include "chorus/dds/bus.hpp"
#include "chorus/version.hpp"

TEST_CASE("the recorded Fast DDS version is the one common/dds is compiled with", "[version]") {
  CHECK(chorus::build_version().fastdds == chorus::dds::fastdds_version());
}
