#include "chorus/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "chorus/environment.hpp"
#include "chorus/json_io.hpp"
#include "chorus/version.hpp"

namespace chorus {
namespace {

constexpr const char* kMagic = "chorus-learner-checkpoint 1";

void write_all_and_sync(const std::string& path, const std::string& bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path + ": cannot create (" + std::strerror(errno) + ")");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string error = std::strerror(errno);
      ::close(fd);
      throw std::runtime_error(path + ": write failed (" + error + ")");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) throw std::runtime_error(path + ": fsync/close failed");
}

void sync_directory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // best effort: the rename itself is atomic
  ::fsync(fd);
  ::close(fd);
}

/// The critic estimator's part of a checkpoint body into `s`.
void read_critic_state(const nlohmann::json& c, LearnerState& s) {
  s.critic.weights = c.at("weights").get<std::vector<double>>();
  s.critic.trace = c.at("trace").get<std::vector<double>>();
  s.critic.reward_rate = c.at("reward_rate");
  s.actor_trace = c.at("actor_trace").get<std::vector<double>>();
  if (c.contains("actor_rms")) s.actor_rms = c.at("actor_rms").get<std::vector<double>>();
  s.have_pending = c.at("have_pending");
  s.pending_index = c.at("pending_index").get<std::vector<std::uint32_t>>();
  s.pending_value = c.at("pending_value").get<std::vector<double>>();
  s.pending_feature_index = c.at("pending_feature_index").get<std::vector<std::uint32_t>>();
  s.pending_feature_value = c.at("pending_feature_value").get<std::vector<double>>();
  s.pending_rho = c.at("pending_rho");
  s.pending_reward = c.at("pending_reward");
  s.pending_step_scale = c.value("pending_step_scale", 1.0);  // absent before --other-step-scale
  if (c.contains("pending_action_features"))  // absent before --estimator expected
    s.pending_action_features = c.at("pending_action_features").get<std::vector<double>>();
}

}  // namespace

void to_json(nlohmann::json& j, const LearnerCounters& c) {
  j = {{"transitions_seen", c.transitions_seen}, {"steps_trained", c.steps_trained},
       {"steps_skipped_other", c.steps_skipped_other}, {"trace_resets", c.trace_resets},
       {"gaps", c.gaps}, {"steps_missed", c.steps_missed}, {"duplicates", c.duplicates},
       {"epoch_changes", c.epoch_changes}, {"bad_batches", c.bad_batches},
       {"nonfinite_updates", c.nonfinite_updates}};
}

void from_json(const nlohmann::json& j, LearnerCounters& c) {
  j.at("transitions_seen").get_to(c.transitions_seen);
  j.at("steps_trained").get_to(c.steps_trained);
  j.at("steps_skipped_other").get_to(c.steps_skipped_other);
  j.at("trace_resets").get_to(c.trace_resets);
  j.at("gaps").get_to(c.gaps);
  j.at("steps_missed").get_to(c.steps_missed);
  j.at("duplicates").get_to(c.duplicates);
  j.at("epoch_changes").get_to(c.epoch_changes);
  j.at("bad_batches").get_to(c.bad_batches);
  j.at("nonfinite_updates").get_to(c.nonfinite_updates);
}

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    hash ^= c;
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

void save_checkpoint(const std::string& path, const LearnerCheckpoint& checkpoint) {
  const LearnerState& s = checkpoint.state;
  const nlohmann::json body_json = {  // the reinforce estimator's state; "critic" below
      {"chorus_version", version_json()},
      {"task", checkpoint.task},
      {"variant", checkpoint.variant},
      {"param_version", checkpoint.param_version},
      {"theta", s.theta},
      {"trace", s.trace},
      {"averaged_update", s.averaged_update},
      {"likelihood_ratio", s.likelihood_ratio},
      {"baseline", s.baseline},
      {"own_stream_broken", s.own_stream_broken},
      {"have_stream", s.have_stream},
      {"actor_id", s.actor_id},
      {"epoch", s.epoch},
      {"next_seq", s.next_seq},
      {"counters", s.counters},
  };
  nlohmann::json full = body_json;
  if (!s.critic.weights.empty())
    full["critic"] = {{"weights", s.critic.weights},
                      {"trace", s.critic.trace},
                      {"reward_rate", s.critic.reward_rate},
                      {"actor_trace", s.actor_trace},
                      {"actor_rms", s.actor_rms},
                      {"have_pending", s.have_pending},
                      {"pending_index", s.pending_index},
                      {"pending_value", s.pending_value},
                      {"pending_feature_index", s.pending_feature_index},
                      {"pending_feature_value", s.pending_feature_value},
                      {"pending_rho", s.pending_rho},
                      {"pending_reward", s.pending_reward},
                      {"pending_step_scale", s.pending_step_scale},
                      {"pending_action_features", s.pending_action_features}};
  const std::string body = full.dump();
  char header[96];
  std::snprintf(header, sizeof header, "%s\n%zu %016llx\n", kMagic, body.size(),
                static_cast<unsigned long long>(fnv1a64(body)));
  const std::filesystem::path target(path);
  const std::string temp = path + ".tmp";
  write_all_and_sync(temp, header + body);
  std::error_code ec;
  std::filesystem::rename(temp, target, ec);
  if (ec) throw std::runtime_error(path + ": rename failed (" + ec.message() + ")");
  sync_directory(target.parent_path());
}

LearnerCheckpoint load_checkpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read the checkpoint");
  std::string magic, sizes;
  std::getline(in, magic);
  if (magic != kMagic) throw InputError(path + ": not a chorus learner checkpoint (first line '" + magic + "')");
  std::getline(in, sizes);
  std::size_t length = 0;
  unsigned long long checksum = 0;
  if (std::sscanf(sizes.c_str(), "%zu %llx", &length, &checksum) != 2)
    throw InputError(path + ": corrupt checkpoint header");
  std::string body(length, '\0');
  in.read(body.data(), static_cast<std::streamsize>(length));
  if (static_cast<std::size_t>(in.gcount()) != length)
    throw InputError(path + ": truncated checkpoint (" + std::to_string(in.gcount()) + " of " +
                     std::to_string(length) + " bytes)");
  if (in.peek() != std::char_traits<char>::eof()) throw InputError(path + ": corrupt checkpoint (trailing bytes)");
  if (fnv1a64(body) != checksum) throw InputError(path + ": corrupt checkpoint (checksum mismatch)");
  try {
    const nlohmann::json j = nlohmann::json::parse(body);
    LearnerCheckpoint out;
    out.task = j.at("task");
    out.variant = j.at("variant");
    out.param_version = j.at("param_version");
    LearnerState& s = out.state;
    s.theta = j.at("theta").get<std::vector<double>>();
    s.trace = j.at("trace").get<std::vector<double>>();
    s.averaged_update = j.at("averaged_update").get<std::vector<double>>();
    s.likelihood_ratio = j.at("likelihood_ratio");
    s.baseline = j.at("baseline");
    s.own_stream_broken = j.at("own_stream_broken");
    s.have_stream = j.at("have_stream");
    s.actor_id = j.at("actor_id");
    s.epoch = j.at("epoch");
    s.next_seq = j.at("next_seq");
    s.counters = j.at("counters").get<LearnerCounters>();
    if (j.contains("critic")) read_critic_state(j.at("critic"), s);
    return out;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": checkpoint body is not valid (" + std::string(e.what()) + ")");
  }
}

}  // namespace chorus
