#include "learner_service.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "chorus/checkpoint.hpp"
#include "chorus/json_io.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/experiment.hpp"
#include "chorus/learner.hpp"
#include "chorus/random.hpp"
#include "chorus/reward_expression.hpp"
#include "chorus/registry.hpp"
#include "chorus/version.hpp"
#include "actor_follower.hpp"
#include "task_learner.hpp"
#include "chorus/dds/recorded_stream.hpp"
#include "chorus/mcap.hpp"
#include "chorus/cadence.hpp"
#include "chorus/app/timing.hpp"
#include "chorus/app/support.hpp"

namespace chorus {
namespace {

using app::Clock;
using app::seconds_since;

using app::join;

/// The task names of a --tasks-from file: one per line, blank lines and '#' comments skipped.
std::vector<std::string> read_task_list(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("--tasks-from " + path + ": cannot read the file");
  std::vector<std::string> names;
  std::string line;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find('#'));
    const std::size_t begin = line.find_first_not_of(" \t\r");
    if (begin == std::string::npos) continue;
    names.push_back(line.substr(begin, line.find_last_not_of(" \t\r") + 1 - begin));
  }
  return names;
}

/// `text` with every "{task}" replaced by `task`.
std::string with_task(std::string text, const std::string& task) {
  static const std::string kPlaceholder = "{task}";
  for (std::size_t at = text.find(kPlaceholder); at != std::string::npos; at = text.find(kPlaceholder, at + task.size()))
    text.replace(at, kPlaceholder.size(), task);
  return text;
}

}  // namespace

std::vector<std::string> LearnerConfig::tasks() const {
  if (task.empty() && tasks_from.empty())
    throw InputError("--task must name a reward channel of the actor's EnvSpec (or --tasks-from FILE, several)");
  if (!task.empty() && !tasks_from.empty())
    throw InputError("--task " + task + " and --tasks-from " + tasks_from + ": name the tasks one way, not both");
  const std::vector<std::string> names = tasks_from.empty() ? split_commas(task) : read_task_list(tasks_from);
  const std::string given = tasks_from.empty() ? "--task '" + task + "'" : "--tasks-from " + tasks_from;
  if (names.empty()) throw InputError(given + " names no task (expected reward channel names)");
  for (std::size_t i = 0; i < names.size(); ++i) {
    (void)dds::task_partition(names[i]);  // the task's parameters go to its own DDS partition
    for (std::size_t j = 0; j < i; ++j)
      if (names[j] == names[i]) throw InputError(given + ": task '" + names[i] + "' is named twice");
  }
  return names;
}

std::vector<TaskFiles> LearnerConfig::task_files() const {
  const std::vector<std::string> names = tasks();
  const bool several = names.size() > 1;
  if (several && !checkpoint.empty() && checkpoint.find("{task}") == std::string::npos)
    throw InputError("--checkpoint " + checkpoint + ": " + std::to_string(names.size()) +
                     " tasks need one file each: a pattern with {task} (e.g. ckpt/{task}.ckpt)");
  std::vector<TaskFiles> files;
  for (const std::string& name : names)
    files.push_back({name, with_task(checkpoint, name), out.empty() || !several ? out : out + "/" + name});
  return files;
}

std::map<std::string, std::string> LearnerConfig::reward_expressions() const {
  if (rewards.empty()) return {};
  const std::vector<std::string> names = tasks();
  std::map<std::string, std::string> expressions;
  for (const std::string& given : rewards) {
    // TASK=EXPR when the text before the first '=' is a task's name (and not the start of '==').
    const std::size_t eq = given.find('=');
    const bool named = eq != std::string::npos && given.compare(eq, 2, "==") != 0 &&
                       std::find(names.begin(), names.end(), given.substr(0, eq)) != names.end();
    if (!named && (names.size() > 1 || rewards.size() > 1))
      throw InputError("--reward '" + given + "': expected TASK=EXPR with TASK one of the tasks (" + join(names) +
                       "): with several tasks or several --reward, each names its task");
    const std::string for_task = named ? given.substr(0, eq) : names.front();
    const std::string expression = named ? given.substr(eq + 1) : given;
    if (expression.find_first_not_of(" \t") == std::string::npos)
      throw InputError("--reward '" + given + "': an empty expression (expected TASK=EXPR)");
    if (!expressions.emplace(for_task, expression).second)
      throw InputError("--reward '" + given + "': task '" + for_task + "' has a --reward already (one expression per task)");
  }
  return expressions;
}

std::string LearnerConfig::label() const {
  const std::vector<std::string> names = tasks();
  return names.size() == 1 ? names[0] : names[0] + "+" + std::to_string(names.size() - 1);
}

void LearnerConfig::validate() const {
  (void)task_files();
  (void)reward_expressions();
  (void)parse_learner_mode(mode);
  (void)learner.resolve("maze");  // ranges of the learner options (the α default is resolved later)
  check_fields(*this);
  dds.validate(dds::kMaxDomainId);
  dds::check_system_name(dds.system);
  if (offline && history.empty()) throw InputError("--offline needs --history PATH... (the recording to learn)");
  if (!history.empty() && !offline && fleet())
    throw InputError("--history with --system " + dds.system +
                     " and no --actor-id: a recording is one actor's stream, and a fleet's learner learns every actor "
                     "of its system (give --actor-id ID to learn one actor's recording and then its live stream)");
  if (!history.empty()) (void)dds::expand_recording_paths(history, "--history");
}

std::string LearnerConfig::to_json() const { return fields_json(*this).dump(); }

namespace {

/// Reads a task's checkpoint when it exists and checks its task and that its directory is
/// writable (so a corrupt or misplaced checkpoint is a clear error at start); throws InputError.
std::optional<LearnerCheckpoint> read_checkpoint(const TaskFiles& files) {
  std::optional<LearnerCheckpoint> resumed;
  if (files.checkpoint.empty()) return resumed;
  if (std::filesystem::exists(files.checkpoint)) resumed = load_checkpoint(files.checkpoint);
  if (resumed && resumed->task != files.task)
    throw InputError(files.checkpoint + ": a checkpoint of task '" + resumed->task + "', not '" + files.task + "'");
  const std::filesystem::path dir = std::filesystem::absolute(files.checkpoint).parent_path();
  if (::access(dir.c_str(), W_OK) != 0)
    throw InputError(files.checkpoint + ": the directory " + dir.string() + " is not writable");
  return resumed;
}

/// An EnvSpec and the writer that announced it.
struct AnnouncedSpec {
  dds::EnvSpecMsg spec;
  std::uint64_t publisher = 0;
};

/// The first EnvSpec (of --actor-id when given) before `deadline`; none when stopped or
/// timed out.
std::optional<AnnouncedSpec> wait_for_spec(const LearnerConfig& config, dds::Reader<dds::EnvSpecMsg>& reader,
                                           dds::Notifier& notifier, const std::atomic<bool>& stop,
                                           Clock::time_point deadline) {
  AnnouncedSpec found;
  dds::SampleMeta meta;
  while (!stop.load() && Clock::now() < deadline) {  // woken by an EnvSpec (reader) and Stop()
    while (reader.take(found.spec, &meta))
      if (meta.valid_data && (config.actor_id == 0 || found.spec.actor_id == config.actor_id)) {
        found.publisher = meta.publisher;
        return found;
      }
    notifier.wait_for(app::time_until(deadline));
  }
  return std::nullopt;
}

/// Task `task`'s writers. With several tasks in the process a writer DDS-Security refuses is
/// bad input (InputError): the one identity of the process must cover every task.
TaskWriters task_writers(dds::Participant& participant, const std::string& task, std::int32_t strength,
                         bool several) {
  try {
    return {participant.params_writer(task, strength), participant.learner_status_writer(task)};
  } catch (const dds::DdsError& e) {
    if (!several) throw;
    throw InputError("task " + task + ": " + e.what() +
                     "; one process of several tasks holds one identity, whose permissions must cover them all "
                     "(make-identities NAME:learner:TASK1,TASK2,...)");
  }
}

/// The learner's DDS endpoints, made before the EnvSpec wait so that they match meanwhile;
/// the transition reader joins once the learner is ready (LearnerRun::start).
struct LearnerEndpoints {
  LearnerEndpoints(const dds::ParticipantConfig& config, dds::Notifier& wake, const std::vector<std::string>& tasks,
                   std::int32_t strength)
      : participant(config),
        notifier(wake),
        spec_reader(participant.env_spec_reader(&wake)),
        eos_reader(participant.end_of_stream_reader(&wake)),
        actor_status_reader(participant.actor_status_reader(nullptr)) {
    writers.reserve(tasks.size());  // the task learners hold pointers into it
    for (const std::string& task : tasks)
      writers.push_back(task_writers(participant, task, strength, tasks.size() > 1));
  }

  dds::Participant participant;  ///< owned: a learner the actor lost for good starts a new one
  dds::Notifier& notifier;
  std::unique_ptr<dds::Reader<dds::EnvSpecMsg>> spec_reader;
  std::unique_ptr<dds::Reader<dds::EndOfStreamMsg>> eos_reader;
  std::unique_ptr<dds::Reader<dds::ActorStatusMsg>> actor_status_reader;
  std::vector<TaskWriters> writers;  ///< per task, in the order of LearnerConfig::tasks()
  std::unique_ptr<dds::Reader<TransitionBatch>> batch_reader;
};

/// The first EnvSpec within --wait-timeout, as wait_for_spec. A secure learner that hears no
/// actor for kRediscoverSeconds joins again with a new participant (`rejoin`), every
/// kRediscoverSeconds: Fast DDS 2.9.1 can leave one pair of secure participants that started
/// together unauthenticated for good (a race in its security manager, fixed in 2.9.2), and a
/// new participant is discovered and authenticated afresh by every peer.
std::optional<AnnouncedSpec> wait_for_actor(const LearnerConfig& config, LearnerEndpoints* io,
                                            const std::function<LearnerEndpoints*()>& rejoin,
                                            const std::atomic<bool>& stop) {
  constexpr double kRediscoverSeconds = 10.0;  // a secure pair matches within 0.1-2 s when it does
  const auto deadline = Clock::now() + app::seconds(config.wait_timeout);
  for (;;) {
    const bool may_rejoin = io->participant.secure();
    const auto slice = may_rejoin ? std::min(deadline, Clock::now() + app::seconds(kRediscoverSeconds)) : deadline;
    std::optional<AnnouncedSpec> found = wait_for_spec(config, *io->spec_reader, io->notifier, stop, slice);
    if (found || stop.load() || slice >= deadline) return found;
    spdlog::info("no actor heard for {:.0f} s (secure): joining again with a new participant, in case discovery "
                 "failed for one pair",
                 kRediscoverSeconds);
    io = rejoin();
  }
}

/// Why a learner's loop ended (the summary's finished_by).
constexpr const char* kStopped = "stopped";
constexpr const char* kEnded = "end_of_stream";
constexpr const char* kEndedIncomplete = "end_of_stream_incomplete";
constexpr const char* kEndOfHistory = "end_of_history";  ///< offline: the recording ends before its EndOfStream

/// The task learners of one process at work on the stream of the actor they follow: its
/// endpoints, one TaskFeed of TaskLearners (task_learner.hpp), the replacement follower
/// (actor_follower.hpp) and the deadlines of status and checkpoints, driven by one loop that
/// takes each batch once.
class LearnerRun {
 public:
  /// Learns each of `files` as `served` (same order) says from the stream of `first`, over `io`
  /// (null: offline, no DDS).
  LearnerRun(const LearnerConfig& config, std::uint64_t learner_id, LearnerEndpoints* io, const AnnouncedSpec& first,
             const std::vector<TaskFiles>& files, std::vector<ServedSpec> served);

  /// Resumes each task from its `resumed` (if any) and writes the first checkpoints; returns
  /// an exit code on failure (bad or unwritable checkpoint), none when ready.
  std::optional<int> start(const std::vector<std::optional<LearnerCheckpoint>>& resumed);
  /// How to replace the endpoints (and their participant) when the actor has evidently lost
  /// this learner: returns the new ones, the old ones gone.
  void on_reconnect(std::function<LearnerEndpoints*()> reconnect) { reconnect_ = std::move(reconnect); }
  /// Learns until the stream ends or `stop`; then publishes and writes the outputs. Exit code.
  int run(const std::atomic<bool>& stop);
  /// Learns `history` from where the learners stand (the recorded steps before the live ones).
  void learn_history(dds::RecordedStream& history);
  /// Offline: learns `history` and writes the outputs. Exit code (1: a corrupt recording).
  int run_offline(dds::RecordedStream& history);
  /// Live: the first live batch waits until `history` (already learned) reaches it.
  void join_after(dds::RecordedStream& history) { history_ = &history; }

 private:
  /// How long the loop may sleep: until the next deadline (data and Stop() wake it earlier).
  std::chrono::milliseconds wait_budget() const;
  void take_batches(const std::atomic<bool>& stop);
  /// Takes the followed stream's next batches from the reader into group_ (at most
  /// TaskFeed::kGroupBatches, and until TaskFeed::kGroupSteps steps, when several tasks share
  /// the feed; else one);
  /// returns how many.
  std::size_t take_group(const std::atomic<bool>& stop);
  void take_spec_updates();
  void take_stream_news();
  /// A new participant when the followed actor has been silent far longer than the lease: see
  /// the definition.
  void rejoin_if_dropped();
  /// Live with --history: replays the recording until it reaches `live_seq` (the first live
  /// step), re-reading files that are still being written, for at most --history-wait s
  /// without progress; what is still missing then is a counted gap.
  void reach_live(std::uint64_t live_seq, const std::atomic<bool>& stop);
  void report_status();
  /// finished_by when the stream is over, null while it goes on.
  const char* stream_over() const;
  /// A fleet's stream_over(): when every member ended and its steps arrived (or cannot arrive).
  const char* fleet_over() const;
  /// A fleet's EnvSpecs: members join, restart, and leave (their streams dropped).
  void take_fleet_specs();
  /// How far every task got in `actor_id`'s stream (0: no stream of it).
  std::uint64_t stream_reached(std::uint64_t actor_id) const;
  void finish(const char* finished_by);

  const LearnerConfig& config_;
  const std::uint64_t learner_id_;
  LearnerEndpoints* io_;
  SharedStream shared_;
  TaskFeed feed_;
  dds::FlowMode flow_;
  Clock::time_point end_seen_at_ = Clock::now();
  Clock::time_point last_data_at_ = Clock::now();
  bool stream_data_seen_ = false;  ///< a batch of the followed stream arrived (reset when following another)
  bool backlog_ = false;           ///< take_batches left batches in the reader (at a deadline)
  Clock::time_point last_status_at_ = Clock::now();  ///< the followed actor's last ActorStatus
  Clock::time_point last_rejoin_{};  ///< the last rejoin_if_dropped() (none yet: the epoch)
  std::function<LearnerEndpoints*()> reconnect_;
  std::string mixed_version_warned_;  ///< the actor version last warned about (versions mix)
  app::PeriodicDeadline status_due_;
  app::PeriodicDeadline checkpoint_due_;
  dds::RecordedStream* history_ = nullptr;  ///< live with --history: until the live stream is reached
  std::vector<TransitionBatch> group_;  ///< take_group's batches, reused
};

LearnerRun::LearnerRun(const LearnerConfig& config, std::uint64_t learner_id, LearnerEndpoints* io,
                       const AnnouncedSpec& first, const std::vector<TaskFiles>& files,
                       std::vector<ServedSpec> served)
    : config_(config),
      learner_id_(learner_id),
      io_(io),
      shared_(first.spec, first.publisher, config.actor_id),
      flow_(served.front().flow),
      status_due_(config.dds.status_period, shared_.run_start),
      checkpoint_due_(config.checkpoint_every,
                      shared_.run_start + std::chrono::duration_cast<Clock::duration>(
                                              std::chrono::duration<double>(config.checkpoint_every))) {
  if (io && config.fleet()) shared_.fleet.emplace(first.spec, first.publisher, Clock::now());
  for (std::size_t i = 0; i < files.size(); ++i)
    feed_.add(std::make_unique<TaskLearner>(config, files[i], learner_id, shared_, std::move(served[i]), feed_.batch(),
                                            feed_.problem(), io ? &io->writers[i] : nullptr, files.size() > 1));
}

std::optional<int> LearnerRun::start(const std::vector<std::optional<LearnerCheckpoint>>& resumed) {
  for (std::size_t i = 0; i < feed_.tasks().size(); ++i)
    if (const std::optional<int> failed = feed_.tasks()[i]->start(resumed[i])) return failed;
  if (io_) {
    io_->batch_reader = io_->participant.transition_reader(flow_, &io_->notifier, &shared_.follower.spec());
    spdlog::info("transition stream: {}", io_->batch_reader->data_sharing()
                                              ? "bounded type, Fast DDS data sharing with an actor on this host"
                                              : "unbounded type, transports only");
  }
  for (const auto& task : feed_.tasks()) task->publish();  // now, so the actor's schedule includes each task
  return std::nullopt;
}

void LearnerRun::take_fleet_specs() {
  FleetMembers& fleet = *shared_.fleet;
  for (std::uint64_t lost : io_->spec_reader->take_lost_publishers())
    if (const std::optional<std::uint64_t> gone = fleet.lost(lost))
      for (const auto& task : feed_.tasks()) task->drop_stream(*gone);
  dds::EnvSpecMsg newer;
  dds::SampleMeta meta;
  while (io_->spec_reader->take(newer, &meta))
    if (meta.valid_data) fleet.offer(newer, meta.publisher, Clock::now());
  for (const auto& task : feed_.tasks()) task->publish_if_stale();  // a new member gets θ at once
}

void LearnerRun::take_spec_updates() {
  if (shared_.fleet) return take_fleet_specs();
  ActorFollower& follower = shared_.follower;
  for (std::uint64_t lost : io_->spec_reader->take_lost_publishers()) follower.lost(lost);
  dds::EnvSpecMsg newer;
  dds::SampleMeta meta;
  while (io_->spec_reader->take(newer, &meta))
    if (meta.valid_data) follower.offer(newer, meta.publisher);
  if (follower.maybe_switch(Clock::now())) {
    shared_.end_total.reset();
    stream_data_seen_ = false;
  }
  for (const auto& task : feed_.tasks()) task->publish_if_stale();
}

void LearnerRun::take_batches(const std::atomic<bool>& stop) {
  // Behind the actor (many tasks, a lossless stream) the reader never runs dry: leave at the
  // next deadline, so that status, checkpoints and the stream's news keep their pace; the
  // batches wait in the reader, in order.
  const Clock::time_point leave_at = Clock::now() + std::max(wait_budget(), std::chrono::milliseconds(10));
  backlog_ = false;
  while (!stop.load()) {
    const std::size_t taken = take_group(stop);
    if (taken == 0) return;
    feed_.on_batches(group_, taken);
    if (shared_.fleet)  // the order the streams were learned in (tests replay it in process)
      spdlog::debug("fleet batch: actor {} epoch {} seq {} size {}", group_[0].actor_id, group_[0].epoch,
                    group_[0].first_seq, group_[0].size());
    if (Clock::now() >= leave_at) {
      backlog_ = true;
      return;
    }
  }
}

std::size_t LearnerRun::take_group(const std::atomic<bool>& stop) {
  // Several tasks learn a backlog task by task (TaskFeed::on_batches); one task, or a fleet
  // (whose members' batches interleave), one batch at a time.
  const std::size_t most = shared_.fleet || feed_.tasks().size() == 1 ? 1 : TaskFeed::kGroupBatches;
  if (group_.size() < most) group_.resize(most);
  std::size_t taken = 0, steps = 0;
  dds::SampleMeta meta;
  while (taken < most && steps < TaskFeed::kGroupSteps && !stop.load() && io_->batch_reader->take(group_[taken], &meta)) {
    const TransitionBatch& batch = group_[taken];
    if (!meta.valid_data) continue;
    const bool ours = shared_.fleet ? shared_.fleet->heard(batch.actor_id, Clock::now())
                                    : batch.actor_id == shared_.follower.spec().actor_id;
    if (!ours) {
      ++shared_.foreign_batches;
      continue;
    }
    last_data_at_ = Clock::now();
    stream_data_seen_ = true;
    shared_.follower.heard(last_data_at_);
    if (history_) reach_live(batch.first_seq, stop);  // the first live batch: nothing waits before it
    ++taken;
    steps += batch.size();
  }
  return taken;
}

void LearnerRun::take_stream_news() {
  dds::SampleMeta meta;
  dds::EndOfStreamMsg eos;
  const dds::EnvSpecMsg& spec = shared_.follower.spec();
  while (io_->eos_reader->take(eos, &meta))
    if (meta.valid_data && shared_.fleet) shared_.fleet->ended(eos, Clock::now());
    else if (meta.valid_data && eos.actor_id == spec.actor_id && eos.epoch == spec.epoch && !shared_.end_total) {
      shared_.end_total = eos.total_steps;
      end_seen_at_ = Clock::now();
      spdlog::info("actor announced the end of its stream at {} steps", eos.total_steps);
    }
  dds::ActorStatusMsg actor_status;
  while (io_->actor_status_reader->take(actor_status, &meta))
    if (meta.valid_data && shared_.fleet && shared_.fleet->members().count(actor_status.actor_id)) {
      shared_.fleet->status(actor_status.actor_id, actor_status.steps);
      last_status_at_ = Clock::now();
    } else if (meta.valid_data && !shared_.fleet && actor_status.actor_id == spec.actor_id) {
      shared_.actor_steps = actor_status.steps;
      last_status_at_ = Clock::now();
      shared_.follower.heard(last_status_at_);
      if (actor_status.version != version_id() && actor_status.version != mixed_version_warned_) {
        spdlog::warn("the actor runs chorus {}, this learner {}: versions mix on this domain", actor_status.version,
                     version_id());
        mixed_version_warned_ = actor_status.version;
      }
    }
}

// Discovery can end up one-sided: the discovery server (or the actor) dropped this learner at
// its lease (a stop of about the lease, a loss burst), while this side never saw them go, so
// nothing is re-announced and no step comes again (tools/chaos: twice in 231 faults). A new
// status writer did not help; a new participant has a new GUID prefix, which every peer
// discovers afresh. Judged by silence: no batch and no ActorStatus for kSilentSeconds.
void LearnerRun::rejoin_if_dropped() {
  constexpr double kSilentSeconds = 12.0;  // three participant leases (4 s in deploy/qos)
  constexpr double kRetrySeconds = 20.0;
  if (!io_ || !reconnect_ || shared_.end_total || feed_.tasks().front()->learner().counters().transitions_seen == 0)
    return;
  if (shared_.fleet && shared_.fleet->members().empty()) return;  // every actor gone: nobody to rejoin
  const double silent = seconds_since(std::max(last_data_at_, last_status_at_));
  if (silent < kSilentSeconds || seconds_since(last_rejoin_) < kRetrySeconds) return;
  spdlog::warn("nothing from actor {:016x} for {:.1f} s (at step {}): joining again with a new participant, in case "
               "it dropped this learner",
               shared_.follower.spec().actor_id, silent, feed_.next_seq());
  io_ = reconnect_();
  io_->batch_reader = io_->participant.transition_reader(flow_, &io_->notifier, &shared_.follower.spec());
  last_rejoin_ = Clock::now();
  ++shared_.rejoins;
  for (std::size_t i = 0; i < feed_.tasks().size(); ++i) {
    feed_.tasks()[i]->rebind(&io_->writers[i]);
    feed_.tasks()[i]->publish();
  }
}

void LearnerRun::report_status() {
  for (const auto& task : feed_.tasks()) task->report_status();
}

void LearnerRun::learn_history(dds::RecordedStream& history) {
  history.set_decode_signals(!config_.rewards.empty());  // only a --reward task reads them
  // From the first step some task lacks: the others skip what they learned already.
  const dds::HistoryReport report = history.replay(feed_.next_seq(), feed_.batch(), [this](const TransitionBatch&) {
    feed_.on_batch();  // the replay decodes into the feed's batch and hands it out
    if (status_due_.due(Clock::now())) report_status();
  });
  nlohmann::json& r = shared_.history_report;
  if (r.is_null()) r = {{"files", report.files}, {"replays", 0}, {"batches", 0}};
  r["replays"] = r["replays"].get<std::uint64_t>() + 1;
  r["batches"] = r["batches"].get<std::uint64_t>() + report.batches;
  r["other_batches"] = report.other_batches;
  r["skipped_batches"] = report.skipped_batches;  // of the last read: already learned, not decoded
  r["next_seq"] = feed_.next_seq();
  r["truncations"] = report.truncations;
  const bool first = r["replays"].get<std::uint64_t>() == 1;
  spdlog::log(first ? spdlog::level::info : spdlog::level::debug, "history: {} batches from {} file(s), next step {}{}",
              report.batches, report.files, feed_.next_seq(),
              report.truncations.empty() ? "" : " (a file ends early: " + report.truncations.back() + ")");
}

void LearnerRun::reach_live(std::uint64_t live_seq, const std::atomic<bool>& stop) {
  auto progress_at = Clock::now();
  while (!stop.load() && feed_.next_seq() < live_seq && seconds_since(progress_at) < config_.history_wait) {
    const std::uint64_t before = feed_.next_seq();
    learn_history(*history_);  // the recorder closes a chunk at least every --flush-every s
    if (feed_.next_seq() > before) progress_at = Clock::now();
    const Clock::time_point retry_at = Clock::now() + std::chrono::milliseconds(100);
    while (feed_.next_seq() < live_seq && !stop.load() && Clock::now() < retry_at)
      io_->notifier.wait_for(std::chrono::duration_cast<std::chrono::milliseconds>(retry_at - Clock::now()));
  }
  if (feed_.next_seq() < live_seq)
    spdlog::warn("the recording ends at step {}, the live stream starts at {}: a gap", feed_.next_seq(), live_seq);
  else
    spdlog::info("history reached the live stream (first live step {}, next step {}, {} reads of the recording)",
                 live_seq, feed_.next_seq(), shared_.history_report["replays"].get<std::uint64_t>());
  shared_.history_report["live_from"] = live_seq;
  history_ = nullptr;
}

int LearnerRun::run_offline(dds::RecordedStream& history) {
  int code = 0;
  try {
    learn_history(history);
  } catch (const mcap::McapError& e) {
    spdlog::error("{} (learned up to step {})", e.what(), feed_.next_seq());
    code = 1;
  } catch (const InputError& e) {
    spdlog::error("{} (learned up to step {})", e.what(), feed_.next_seq());
    code = kExitBadInput;
  }
  shared_.end_total = history.end_total();
  finish(shared_.end_total && feed_.next_seq() >= *shared_.end_total ? kEnded : kEndOfHistory);
  return code;
}

std::uint64_t LearnerRun::stream_reached(std::uint64_t actor_id) const {
  std::uint64_t lowest = std::numeric_limits<std::uint64_t>::max();
  for (const auto& task : feed_.tasks()) lowest = std::min(lowest, task->stream_next_seq(actor_id).value_or(0));
  return lowest;
}

const char* LearnerRun::fleet_over() const {
  const auto& members = shared_.fleet->members();
  if (members.empty()) return nullptr;  // every actor gone without its end: a new one may come
  bool complete = true;
  for (const auto& [actor_id, m] : members) {
    if (!m.end_total) return nullptr;
    if (*m.end_total == 0 || stream_reached(actor_id) >= *m.end_total) continue;
    complete = false;
    // Realtime owes nothing after the grace; lossless owes the steps written after it matched
    // (none when none arrived), for at most 30 s of silence.
    const double quiet = seconds_since(m.quiet_since);
    if (quiet < config_.end_grace) return nullptr;
    if (flow_ == dds::FlowMode::kLossless && m.data_seen && quiet <= 30.0) return nullptr;
  }
  return complete ? kEnded : kEndedIncomplete;
}

const char* LearnerRun::stream_over() const {
  if (shared_.fleet) return fleet_over();
  if (!shared_.end_total) return nullptr;
  const std::uint64_t end_total = *shared_.end_total;
  const bool complete = feed_.next_seq() >= end_total;
  const auto quiet_since = std::max(end_seen_at_, last_data_at_);
  const bool quiet = seconds_since(quiet_since) >= config_.end_grace;
  if (complete || (quiet && flow_ == dds::FlowMode::kRealtime) || end_total == 0)
    return complete ? kEnded : kEndedIncomplete;
  // Lossless owes a learner only the steps written after it matched: none arrived, none are owed.
  if (quiet && !stream_data_seen_) {
    spdlog::warn("the actor ended its stream at {} before sending this learner a step (it has {}): it joined too late",
                 end_total, feed_.next_seq());
    return kEndedIncomplete;
  }
  if (quiet && flow_ == dds::FlowMode::kLossless && seconds_since(quiet_since) > 30.0) {
    spdlog::warn("lossless stream ended at {} but only {} steps arrived", end_total, feed_.next_seq());
    return kEndedIncomplete;
  }
  return nullptr;
}

std::chrono::milliseconds LearnerRun::wait_budget() const {
  const Clock::time_point now = Clock::now();
  Clock::time_point until = status_due_.next();
  if (!config_.checkpoint.empty()) until = std::min(until, checkpoint_due_.next());
  // The end-grace and silent-actor rules are judged by the clock alone: look again soon.
  bool fleet_ending = false;
  if (shared_.fleet)
    for (const auto& member : shared_.fleet->members()) fleet_ending |= member.second.end_total.has_value();
  if (shared_.end_total || shared_.follower.candidate() || fleet_ending)
    until = std::min(until, now + std::chrono::milliseconds(100));
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::max(until - now, Clock::duration::zero()));
}

int LearnerRun::run(const std::atomic<bool>& stop) {
  const char* finished_by = kStopped;
  while (!stop.load()) {
    io_->notifier.wait_for(backlog_ ? std::chrono::milliseconds(0) : wait_budget());
    take_spec_updates();
    take_batches(stop);
    take_stream_news();
    rejoin_if_dropped();
    if (!config_.checkpoint.empty() && checkpoint_due_.due(Clock::now()))
      for (const auto& task : feed_.tasks()) task->save_checkpoint_logged(false);
    if (status_due_.due(Clock::now())) report_status();
    if (const char* over = stream_over()) {
      finished_by = over;
      break;
    }
  }
  finish(finished_by);
  return 0;
}

void LearnerRun::finish(const char* finished_by) {
  for (const auto& task : feed_.tasks()) task->finish_stream();
  const Clock::time_point deadline = Clock::now() + std::chrono::seconds(2);  // for every task together
  for (const auto& task : feed_.tasks()) task->wait_acknowledged(deadline);
  for (const auto& task : feed_.tasks()) task->write_outputs(finished_by);
}

/// Each task's checkpoint, read (InputError for a bad one).
std::vector<std::optional<LearnerCheckpoint>> read_checkpoints(const std::vector<TaskFiles>& files) {
  std::vector<std::optional<LearnerCheckpoint>> resumed;
  for (const TaskFiles& f : files) resumed.push_back(read_checkpoint(f));
  return resumed;
}

/// Every task's side of `spec`, in the order of `files` (InputError naming the task when
/// there are several).
std::vector<ServedSpec> serve_all(const LearnerConfig& config, const std::vector<TaskFiles>& files,
                                  const dds::EnvSpecMsg& spec) {
  std::vector<ServedSpec> served;
  for (const TaskFiles& f : files) served.push_back(serve(config, f.task, spec));
  return served;
}

/// Offline: learns the recording named by --history without joining a domain. Exit code.
int learn_offline(const LearnerConfig& config, std::uint64_t learner_id, const std::vector<TaskFiles>& files,
                  const std::vector<std::optional<LearnerCheckpoint>>& resumed) {
  std::optional<dds::RecordedStream> history;
  std::vector<ServedSpec> served;
  try {
    history.emplace(dds::expand_recording_paths(config.history, "--history"));
    served = serve_all(config, files, history->spec());
  } catch (const mcap::McapError& e) {
    spdlog::error("{}", e.what());
    return 1;
  } catch (const InputError& e) {
    spdlog::error("{}", e.what());
    return kExitBadInput;
  }
  const dds::EnvSpecMsg& spec = history->spec();
  spdlog::info("offline: learning the recording of actor {:016x} epoch {}: {} with tasks [{}], behavior {}",
               spec.actor_id, spec.epoch, spec.shape.name, join(spec.shape.reward_names), spec.behavior);
  LearnerRun run(config, learner_id, nullptr, AnnouncedSpec{spec, 0}, files, std::move(served));
  if (const std::optional<int> failed = run.start(resumed)) return *failed;
  return run.run_offline(*history);
}

/// The recording named by --history, checked to be the stream of the live actor `live`;
/// throws InputError (another environment or stream) or mcap::McapError.
dds::RecordedStream open_history(const LearnerConfig& config, const dds::EnvSpecMsg& live) {
  dds::RecordedStream history(dds::expand_recording_paths(config.history, "--history"));
  const dds::EnvSpecMsg& recorded = history.spec();
  if (recorded.shape.name != live.shape.name || recorded.config_text != live.config_text)
    throw InputError("--history: a recording of another environment (" + recorded.shape.name +
                     ") than the live actor's (" + live.shape.name + ")");
  if (recorded.actor_id != live.actor_id || recorded.epoch != live.epoch)
    throw InputError("--history: a recording of actor " + std::to_string(recorded.actor_id) + " epoch " +
                     std::to_string(recorded.epoch) + ", not of the live actor " + std::to_string(live.actor_id) +
                     " epoch " + std::to_string(live.epoch));
  return history;
}

}  // namespace

LearnerService::LearnerService(LearnerConfig config) : config_(std::move(config)) { config_.validate(); }

int LearnerService::Run() {
  const std::uint64_t learner_id = app::derive_process_id();
  spdlog::info("learner {:016x} config {}", learner_id, config_.to_json());
  const std::vector<TaskFiles> files = config_.task_files();
  const std::vector<std::string> tasks = config_.tasks();
  std::vector<std::optional<LearnerCheckpoint>> resumed;
  try {
    resumed = read_checkpoints(files);
  } catch (const InputError& e) {
    spdlog::error("{}", e.what());
    return kExitBadInput;
  }
  if (config_.offline) return learn_offline(config_, learner_id, files, resumed);
  dds::ParticipantConfig participant_config;
  participant_config.domain = config_.dds.domain;
  participant_config.profiles_file = config_.dds.profiles;
  participant_config.name = "chorus-learner-" + config_.label();
  participant_config.system = config_.dds.system;
  participant_config.data_sharing = config_.dds.data_sharing_allowed();
  std::unique_ptr<LearnerEndpoints> io;
  const auto rejoin = [&] {
    io.reset();  // the old participant leaves (the actor may still list it) before the new one joins
    io = std::make_unique<LearnerEndpoints>(participant_config, notifier_, tasks, config_.ownership_strength);
    return io.get();
  };
  const std::optional<AnnouncedSpec> first = wait_for_actor(config_, rejoin(), rejoin, stop_);
  if (!first) {
    if (stop_.load()) return 0;
    spdlog::error("no actor on domain {} within --wait-timeout {} s (is chorus-actor running with --domain {}?)",
                  config_.dds.domain, config_.wait_timeout, config_.dds.domain);
    return kExitNoActor;
  }
  const dds::EnvSpecMsg& spec = first->spec;
  spdlog::info("{} actor {:016x} epoch {}: {} with tasks [{}], behavior {}, flow {}, seed {}",
               config_.fleet() ? "a fleet (system " + config_.dds.system + "): every actor like" : std::string("following"),
               spec.actor_id, spec.epoch, spec.shape.name, join(spec.shape.reward_names), spec.behavior, spec.flow, spec.seed);
  std::vector<ServedSpec> served;
  std::optional<dds::RecordedStream> history;
  try {
    served = serve_all(config_, files, spec);
    if (!config_.history.empty()) history.emplace(open_history(config_, spec));
  } catch (const std::exception& e) {  // InputError, mcap::McapError
    spdlog::error("cannot serve the EnvSpec of actor {:016x}: {}", spec.actor_id, e.what());
    return kExitBadInput;
  }
  LearnerRun run(config_, learner_id, io.get(), *first, files, std::move(served));
  run.on_reconnect(rejoin);
  if (const std::optional<int> failed = run.start(resumed)) return *failed;
  if (history) {
    run.learn_history(*history);
    run.join_after(*history);
  }
  return run.run(stop_);
}

}  // namespace chorus
