#include <unistd.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <set>

#include "chorus/dds/bus.hpp"
#include "commands.hpp"
#include "text.hpp"

namespace chorus::monitor {
namespace {

double seconds_between(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// The latest status sample of one key (a learner's task, an actor id) and what became of it.
struct Tracked {
  nlohmann::json last;               ///< last valid data
  std::string participant_guid;      ///< its writer's participant
  std::string instance_state = "alive";
  Clock::time_point last_sample;     ///< reception of the last valid sample
  Clock::time_point first_sample;
  std::size_t samples = 0;
};

/// Whether a tracked key is alive, finished or gone, and why.
struct Liveness {
  std::string state;
  std::string reason;
  double age = 0.0;
};

Liveness liveness_of(const Tracked& t, const DomainObserver& observer, double lease, Clock::time_point now) {
  Liveness l;
  l.age = seconds_between(t.last_sample, now);
  ParticipantInfo participant;
  const bool known = observer.find_participant(t.participant_guid, participant);
  if (t.instance_state != "alive") l.reason = "writer gone (" + t.instance_state + ")";
  else if (known && !participant.alive) l.reason = "participant " + participant.gone_reason;
  else if (l.age > lease) l.reason = "no status for " + fmt_age(l.age) + " (lease " + fmt(lease) + " s)";
  if (!l.reason.empty()) l.state = "gone";
  else l.state = t.last.value("finished", false) ? "finished" : "alive";
  return l;
}

/// Latest Fast DDS statistics of one writer or reader.
struct EndpointStatistics {
  double throughput = NAN;  // B/s
  std::map<std::string, std::uint64_t> counts;  // data_count, resent_datas, heartbeat_count, gap_count, acknack_count
  std::uint64_t sent_packets = 0, sent_bytes = 0, lost_packets = 0, lost_bytes = 0;
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> sent_to, lost_to;  // locator -> packets, bytes
};

struct LatencyWindow {
  std::deque<std::pair<Clock::time_point, double>> values;  // ns
  std::uint64_t total = 0;
};

class StatusModel {
 public:
  StatusModel(DomainObserver& observer, const StatusOptions& options) : observer_(observer), options_(options) {}

  void on_learner(const nlohmann::json& data, const SampleMeta& meta) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (meta.valid_data) {
      instance_key_[meta.instance] = data["task"].get<std::string>();
      update(learners_[data["task"].get<std::string>()], data, meta);
    } else if (auto it = instance_key_.find(meta.instance); it != instance_key_.end()) {
      learners_[it->second].instance_state = meta.instance_state;
    }
  }

  void on_actor(const nlohmann::json& data, const SampleMeta& meta) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (meta.valid_data) {
      const std::string key = hex_id(data["actor_id"].get<std::uint64_t>());
      instance_key_[meta.instance] = key;
      update(actors_[key], data, meta);
    } else if (auto it = instance_key_.find(meta.instance); it != instance_key_.end()) {
      actors_[it->second].instance_state = meta.instance_state;
    }
  }

  void on_recorder(const nlohmann::json& data, const SampleMeta& meta) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (meta.valid_data) {
      const std::string key = hex_id(data["recorder_id"].get<std::uint64_t>());
      instance_key_[meta.instance] = key;
      update(recorders_[key], data, meta);
    } else if (auto it = instance_key_.find(meta.instance); it != instance_key_.end()) {
      recorders_[it->second].instance_state = meta.instance_state;
    }
  }

  void on_params(const nlohmann::json& data, const SampleMeta& meta) {
    if (!meta.valid_data) return;
    std::lock_guard<std::mutex> lock(mutex_);
    auto& p = params_[data["task"].get<std::string>()];
    p.version = data["version"].get<std::uint32_t>();
    p.stream_seq = data["stream_seq"].get<std::uint64_t>();
    p.received = meta.received;
    p.source_time = meta.source_time;
  }

  void on_env_spec(const nlohmann::json& data, const SampleMeta& meta) {
    if (!meta.valid_data) return;
    std::lock_guard<std::mutex> lock(mutex_);
    reward_names_[hex_id(data["actor_id"].get<std::uint64_t>())] = data["reward_names"].get<std::vector<std::string>>();
  }

  void on_statistics(const StatisticsSample& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++statistics_samples_;
    ++statistics_by_topic_[s.topic];
    reporters_.insert(s.reporter);
    if (s.topic == "history2history_latency") {
      auto& w = latency_[{s.entity_guid, s.peer_guid}];
      w.values.emplace_back(s.received, s.value);
      ++w.total;
      while (w.values.size() > 1 && seconds_between(w.values.front().first, s.received) > kLatencyWindow)
        w.values.pop_front();
      return;
    }
    auto& e = endpoint_stats_[s.entity_guid];
    if (s.topic == "publication_throughput" || s.topic == "subscription_throughput") e.throughput = s.value;
    else if (s.topic == "rtps_sent") e.sent_to[s.peer_guid] = {s.count, s.bytes};
    else if (s.topic == "rtps_lost") e.lost_to[s.peer_guid] = {s.count, s.bytes};
    else e.counts[s.topic] = s.count;
  }

  nlohmann::json snapshot() const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = Clock::now();
    nlohmann::json out = {{"time", unix_now()}, {"lease_s", options_.lease}};
    out["actors"] = nlohmann::json::array();
    std::uint64_t actor_steps = 0;
    for (const auto& [key, t] : actors_) {
      const auto l = liveness_of(t, observer_, options_.lease, now);
      nlohmann::json row = t.last;
      row["actor_id"] = key;
      row["state"] = l.state;
      row["gone_reason"] = l.reason;
      row["age_s"] = l.age;
      row["participant"] = participant_label(t.participant_guid);
      row["status_samples"] = t.samples;
      const std::int32_t policy = t.last.value("current_policy", -1);
      row["current_policy_index"] = policy;
      row["current_policy"] = policy_name(key, policy);
      if (l.state != "gone") actor_steps = std::max(actor_steps, t.last.value("steps", std::uint64_t{0}));
      out["actors"].push_back(row);
    }
    out["learners"] = nlohmann::json::array();
    for (const auto& [task, t] : learners_) {
      const auto l = liveness_of(t, observer_, options_.lease, now);
      nlohmann::json row = t.last;
      row["learner_id"] = hex_id(t.last.value("learner_id", std::uint64_t{0}));
      row["actor_id"] = hex_id(t.last.value("actor_id", std::uint64_t{0}));
      row["state"] = l.state;
      row["gone_reason"] = l.reason;
      row["age_s"] = l.age;
      row["participant"] = participant_label(t.participant_guid);
      row["status_samples"] = t.samples;
      row["dropped_steps"] = t.last.value("steps_missed", std::uint64_t{0});
      if (auto p = params_.find(task); p != params_.end()) {
        row["params_published_version"] = p->second.version;
        row["params_age_s"] = seconds_between(p->second.received, now);
        row["params_age_steps"] = actor_steps > p->second.stream_seq ? actor_steps - p->second.stream_seq : 0;
      } else {
        row["params_published_version"] = nullptr;
        row["params_age_s"] = nullptr;
        row["params_age_steps"] = nullptr;
      }
      out["learners"].push_back(row);
    }
    out["fleet"] = fleet_summary(out);
    out["recorders"] = recorder_rows(now);
    out["versions"] = versions_seen(out);
    if (options_.transport) out["transport"] = transport_snapshot(now);
    return out;
  }

 private:
  static constexpr double kLatencyWindow = 5.0;

  struct ParamsSeen {
    std::uint32_t version = 0;
    std::uint64_t stream_seq = 0;
    Clock::time_point received;
    double source_time = 0.0;
  };

  /// The actors not gone, their summed rate, and per actor the tasks of the learners bound to it.
  static nlohmann::json fleet_summary(const nlohmann::json& out) {
    nlohmann::json fleet = {{"actors_alive", 0}, {"steps_per_second", 0.0}, {"learners_by_actor", nlohmann::json::object()}};
    for (const auto& a : out["actors"]) {
      if (a["state"] == "gone") continue;
      fleet["actors_alive"] = fleet["actors_alive"].get<int>() + 1;
      fleet["steps_per_second"] = fleet["steps_per_second"].get<double>() + a.value("steps_per_second", 0.0);
      fleet["learners_by_actor"][a["actor_id"].get<std::string>()] = nlohmann::json::array();
    }
    // A fleet's learner (--system) keeps a stream per actor: it is listed under each, with the
    // steps it received from that actor; another learner under the one actor it follows.
    for (const auto& l : out["learners"]) {
      if (l["state"] == "gone") continue;
      const auto actors = l.value("stream_actors", std::vector<std::uint64_t>{});
      const auto steps = l.value("stream_transitions", std::vector<std::uint64_t>{});
      if (actors.empty() && fleet["learners_by_actor"].contains(l["actor_id"].get<std::string>()))
        fleet["learners_by_actor"][l["actor_id"].get<std::string>()].push_back(l.value("task", "?"));
      for (std::size_t i = 0; i < actors.size() && i < steps.size(); ++i)
        if (fleet["learners_by_actor"].contains(hex_id(actors[i])))
          fleet["learners_by_actor"][hex_id(actors[i])].push_back(l.value("task", "?") + " " + fmt_si(static_cast<double>(steps[i])));
    }
    return fleet;
  }

  /// One row per recorder seen: its last status, its liveness and its participant.
  nlohmann::json recorder_rows(Clock::time_point now) const {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& [key, t] : recorders_) {
      const auto l = liveness_of(t, observer_, options_.lease, now);
      nlohmann::json row = t.last;
      row["recorder_id"] = key;
      row["actor_id"] = hex_id(t.last.value("actor_id", std::uint64_t{0}));
      row["recorder_state"] = t.last.value("state", "?");  // the recorder's own word; "state": liveness
      row["state"] = l.state;
      row["gone_reason"] = l.reason;
      row["age_s"] = l.age;
      row["participant"] = participant_label(t.participant_guid);
      row["status_samples"] = t.samples;
      rows.push_back(row);
    }
    return rows;
  }

  /// {version_id: [who, ...]} over the actors, learners and recorders not gone (a build without the field: "unknown").
  static nlohmann::json versions_seen(const nlohmann::json& out) {
    nlohmann::json versions = nlohmann::json::object();
    for (const auto& a : out["actors"])
      if (a["state"] != "gone") versions[a.value("version", "unknown")].push_back("actor " + a["actor_id"].get<std::string>().substr(0, 8));
    for (const auto& l : out["learners"])
      if (l["state"] != "gone") versions[l.value("version", "unknown")].push_back(l.value("task", "?"));
    for (const auto& r : out["recorders"])
      if (r["state"] != "gone") versions[r.value("version", "unknown")].push_back("recorder " + r["recorder_id"].get<std::string>().substr(0, 8));
    return versions;
  }

  static void update(Tracked& t, const nlohmann::json& data, const SampleMeta& meta) {
    if (t.samples == 0) t.first_sample = meta.received;
    t.last = data;
    t.participant_guid = meta.participant_guid;
    t.instance_state = meta.instance_state;
    t.last_sample = meta.received;
    ++t.samples;
  }

  std::string participant_label(const std::string& prefix) const {
    ParticipantInfo p;
    if (!observer_.find_participant(prefix, p)) return "?";
    return p.name + " pid " + std::to_string(p.pid) + (p.same_host ? "" : " host " + (p.host.empty() ? std::to_string(p.host_id) : p.host));
  }

  std::string policy_name(const std::string& actor, std::int32_t policy) const {
    if (policy < 0) return "initial";
    auto it = reward_names_.find(actor);
    if (it != reward_names_.end() && static_cast<std::size_t>(policy) < it->second.size())
      return it->second[static_cast<std::size_t>(policy)];
    return "task " + std::to_string(policy);
  }

  /// "participant topic" for an endpoint GUID, from discovery.
  nlohmann::json endpoint_label(const std::string& guid, const std::vector<EndpointInfo>& endpoints) const {
    const std::string prefix = guid.substr(0, guid.find('|'));
    const bool participant_entity = guid.size() > prefix.size() && guid.substr(prefix.size()) == "|0.0.1.c1";
    nlohmann::json j = {{"guid", guid},
                        {"participant", participant_label(prefix)},
                        {"topic", nullptr},
                        {"kind", participant_entity ? "participant" : "other"}};
    for (const auto& e : endpoints)
      if (e.guid == guid) {
        j["topic"] = e.topic;
        j["kind"] = e.writer ? "writer" : "reader";
      }
    return j;
  }

  nlohmann::json transport_snapshot(Clock::time_point now) const {
    const auto endpoints = observer_.endpoints();
    nlohmann::json out = {{"statistics_samples", statistics_samples_}, {"by_topic", statistics_by_topic_}};
    nlohmann::json reporters = nlohmann::json::array();
    for (const auto& r : reporters_) reporters.push_back(participant_label(r));
    out["reporters"] = reporters;
    out["endpoints"] = nlohmann::json::array();
    for (const auto& [guid, e] : endpoint_stats_) {
      nlohmann::json row = endpoint_label(guid, endpoints);
      row["throughput_Bps"] = std::isfinite(e.throughput) ? nlohmann::json(e.throughput) : nlohmann::json();
      for (const auto& [name, count] : e.counts) row[name] = count;
      std::uint64_t sp = 0, sb = 0, lp = 0, lb = 0;
      for (const auto& [loc, v] : e.sent_to) { sp += v.first; sb += v.second; }
      for (const auto& [loc, v] : e.lost_to) { lp += v.first; lb += v.second; }
      if (!e.sent_to.empty()) { row["rtps_sent_packets"] = sp; row["rtps_sent_bytes"] = sb; }
      if (!e.lost_to.empty()) { row["rtps_lost_packets"] = lp; row["rtps_lost_bytes"] = lb; }
      out["endpoints"].push_back(row);
    }
    out["latency"] = nlohmann::json::array();
    for (const auto& [pair, w] : latency_) {
      double sum = 0, hi = 0;
      std::size_t n = 0;
      for (const auto& [time, ns] : w.values) {
        if (seconds_between(time, now) > kLatencyWindow) continue;
        sum += ns;
        hi = std::max(hi, ns);
        ++n;
      }
      nlohmann::json row = {{"writer", endpoint_label(pair.first, endpoints)},
                            {"reader", endpoint_label(pair.second, endpoints)},
                            {"samples_total", w.total},
                            {"window_s", kLatencyWindow},
                            {"window_samples", n},
                            {"last_ns", w.values.empty() ? 0.0 : w.values.back().second}};
      row["mean_ns"] = n ? nlohmann::json(sum / static_cast<double>(n)) : nlohmann::json();
      row["max_ns"] = n ? nlohmann::json(hi) : nlohmann::json();
      out["latency"].push_back(row);
    }
    return out;
  }

  DomainObserver& observer_;
  StatusOptions options_;
  mutable std::mutex mutex_;
  std::map<std::string, std::string> instance_key_;
  std::map<std::string, Tracked> learners_;
  std::map<std::string, Tracked> actors_;
  std::map<std::string, Tracked> recorders_;
  std::map<std::string, ParamsSeen> params_;
  std::map<std::string, std::vector<std::string>> reward_names_;
  std::uint64_t statistics_samples_ = 0;
  std::map<std::string, std::uint64_t> statistics_by_topic_;
  std::set<std::string> reporters_;
  std::map<std::string, EndpointStatistics> endpoint_stats_;
  std::map<std::pair<std::string, std::string>, LatencyWindow> latency_;
};

std::string fmt_ns(double ns) {
  if (ns >= 1e9) return fmt(ns / 1e9) + "s";
  if (ns >= 1e6) return fmt(ns / 1e6) + "ms";
  return fmt(ns / 1e3) + "us";
}

std::string count_text(const nlohmann::json& row, const char* key) {
  return row.contains(key) && row[key].is_number() ? std::to_string(row[key].get<std::uint64_t>()) : "-";
}

/// The warning line when the processes on the domain run different builds, else "".
std::string version_warning(const nlohmann::json& versions) {
  if (versions.size() < 2) return "";
  std::string text = "warning: " + std::to_string(versions.size()) + " chorus versions on this domain:";
  for (const auto& [version, who] : versions.items()) {
    std::string names;
    for (const auto& name : who) names += (names.empty() ? "" : ", ") + name.get<std::string>();
    text += " " + version + " (" + names + ");";
  }
  text.back() = '\n';
  return text;
}

/// Actor ids as the tables show them: the first 8 hex digits, or all 16 when two actors share
/// their first 8 (small ids given with --actor-id, as in a fleet).
std::map<std::string, std::string> actor_labels(const nlohmann::json& actors) {
  std::map<std::string, std::string> labels;
  std::set<std::string> prefixes;
  bool collide = false;
  for (const auto& a : actors) collide |= !prefixes.insert(a["actor_id"].get<std::string>().substr(0, 8)).second;
  for (const auto& a : actors) {
    const std::string id = a["actor_id"].get<std::string>();
    labels[id] = collide ? id : id.substr(0, 8);
  }
  return labels;
}

/// With more than one actor: how many are alive, their rate in all, and which learners follow
/// which (a fleet's learner with the steps it received from each actor).
std::string fleet_text(const nlohmann::json& fleet, const std::map<std::string, std::string>& labels) {
  std::string text = "fleet: " + std::to_string(fleet["actors_alive"].get<int>()) + " actors alive, " +
                     fmt_si(fleet["steps_per_second"].get<double>()) + " steps/s in all; learners by actor:";
  for (const auto& [id, tasks] : fleet["learners_by_actor"].items()) {
    std::string names;
    for (const auto& t : tasks) names += (names.empty() ? "" : ", ") + t.get<std::string>();
    const auto label = labels.find(id);
    text += " " + (label == labels.end() ? id : label->second) + " (" + (names.empty() ? "none" : names) + ")";
  }
  return text + "\n";
}

/// The recorders' table (none: no text, a domain without a recorder is the usual case).
std::string render_recorders(const nlohmann::json& recorders) {
  Table table({"RECORDER", "STATE", "RECORDING", "FILES", "BYTES", "STEPS", "STEPS/S", "LAG", "GAPS", "COMPRESSION",
               "MESSAGES", "AGE", "VERSION"});
  std::string gone;
  for (const auto& r : recorders) {
    std::string messages;  // per channel, the topic without its "chorus/" prefix
    const auto names = r.value("channel_names", std::vector<std::string>{});
    const auto counts = r.value("channel_messages", std::vector<std::uint64_t>{});
    for (std::size_t i = 0; i < names.size() && i < counts.size(); ++i)
      messages += (messages.empty() ? "" : " ") + names[i].substr(names[i].find('/') + 1) + ":" + std::to_string(counts[i]);
    table.add({r["recorder_id"].get<std::string>().substr(0, 8), r["state"].get<std::string>(),
               r.value("recorder_state", "?"), count_text(r, "files"), fmt_si(r.value("bytes_written", 0.0)) + "B",
               count_text(r, "steps"), fmt_si(r.value("steps_per_second", 0.0)), count_text(r, "lag_steps"),
               count_text(r, "gaps"), r.value("compression", "?") + " " + fmt(r.value("compression_ratio", 0.0)) + "x",
               messages, fmt_age(r["age_s"].get<double>()), r.value("version", "unknown")});
    if (r["state"] == "gone") gone += "  recorder " + r["recorder_id"].get<std::string>() + ": " + r["gone_reason"].get<std::string>() + "\n";
  }
  return table.empty() ? "" : "\n" + table.render() + gone;
}

std::string render(const nlohmann::json& s, int domain, const StatusOptions& options) {
  std::string text;
  const std::map<std::string, std::string> labels = actor_labels(s["actors"]);
  Table actors({"ACTOR", "STATE", "ENV", "STEPS", "STEPS/S", "BEHAVIOR", "NOW", "FLOW", "LEARNERS", "BLOCKED",
                "FAILED", "AGE", "VERSION"});
  for (const auto& a : s["actors"]) {
    actors.add({labels.at(a["actor_id"].get<std::string>()), a["state"].get<std::string>(), fmt_json(a["env_name"]),
                count_text(a, "steps"), fmt_si(a.value("steps_per_second", 0.0)), fmt_json(a["behavior"]),
                a["current_policy"].get<std::string>(), fmt_json(a["flow"]), count_text(a, "matched_learners"),
                fmt(a.value("blocked_seconds", 0.0)) + "s", count_text(a, "write_failures"),
                fmt_age(a["age_s"].get<double>()), a.value("version", "unknown")});
  }
  Table learners({"LEARNER", "STATE", "MODE", "TRANSITIONS", "STEPS/S", "LAG", "MEAN-RHO", "MAX-RHO", "ESS", "RESETS",
                  "GAPS", "DROPPED", "BAD", "PARAMS", "PARAMS-AGE", "METRIC", "AGE", "VERSION"});
  for (const auto& l : s["learners"]) {
    std::string params = "v" + count_text(l, "params_version");
    std::string params_age = l["params_age_s"].is_number() ? fmt_age(l["params_age_s"].get<double>()) : "-";
    if (l["params_age_steps"].is_number()) params_age += "/" + fmt_si(l["params_age_steps"].get<double>()) + " steps";
    learners.add({l.value("task", "?"), l["state"].get<std::string>(), l.value("mode", "?"),
                  count_text(l, "transitions_seen"), fmt_si(l.value("steps_per_second", 0.0)), count_text(l, "lag_steps"),
                  fmt_json(l["mean_rho"]), fmt_json(l["max_rho"]), fmt_json(l["effective_sample_size"]),
                  count_text(l, "trace_resets"), count_text(l, "gaps"), count_text(l, "steps_missed"),
                  count_text(l, "bad_batches"), params, params_age,
                  l.value("metric", std::string("metric")) + " " + fmt_json(l["metric_value"], 4),
                  fmt_age(l["age_s"].get<double>()), l.value("version", "unknown")});
  }
  char header[160];
  std::snprintf(header, sizeof header, "chorus status  domain %d  (lease %.1f s; Ctrl-C to quit)\n\n", domain,
                options.lease);
  text += header;
  text += version_warning(s["versions"]);
  text += actors.empty() ? "no actor status yet\n" : actors.render();
  if (s["actors"].size() > 1) text += fleet_text(s["fleet"], labels);
  text += "\n";
  text += learners.empty() ? "no learner status yet\n" : learners.render();
  text += render_recorders(s["recorders"]);
  for (const auto& l : s["learners"])
    if (l["state"] == "gone") text += "  " + l["task"].get<std::string>() + ": " + l["gone_reason"].get<std::string>() + "\n";
  for (const auto& a : s["actors"])
    if (a["state"] == "gone") text += "  actor " + a["actor_id"].get<std::string>() + ": " + a["gone_reason"].get<std::string>() + "\n";
  if (s.contains("transport")) {
    const auto& t = s["transport"];
    text += "\ntransport (Fast DDS statistics, " + std::to_string(t["statistics_samples"].get<std::uint64_t>()) +
            " samples from " + std::to_string(t["reporters"].size()) + " participant(s))\n";
    if (t["statistics_samples"].get<std::uint64_t>() == 0)
      text += "  none received: start the services with --profiles deploy/qos/chorus-statistics.xml\n";
    Table e({"ENDPOINT", "TOPIC", "KIND", "THROUGHPUT", "DATA", "RESENT", "HEARTBEATS", "ACKNACKS", "GAPS",
             "SENT-PKTS", "LOST-PKTS"});
    for (const auto& row : t["endpoints"]) {
      e.add({row["participant"].get<std::string>(), fmt_json(row["topic"]), fmt_json(row["kind"]),
             row["throughput_Bps"].is_number() ? fmt_si(row["throughput_Bps"].get<double>()) + "B/s" : "-",
             count_text(row, "data_count"), count_text(row, "resent_datas"), count_text(row, "heartbeat_count"),
             count_text(row, "acknack_count"), count_text(row, "gap_count"), count_text(row, "rtps_sent_packets"),
             count_text(row, "rtps_lost_packets")});
    }
    if (!e.empty()) text += e.render();
    Table lat({"LATENCY (history to history)", "WRITER", "READER", "MEAN", "MAX", "SAMPLES"});
    for (const auto& row : t["latency"]) {
      lat.add({fmt_json(row["writer"]["topic"]), row["writer"]["participant"].get<std::string>(),
               row["reader"]["participant"].get<std::string>(),
               row["mean_ns"].is_number() ? fmt_ns(row["mean_ns"].get<double>()) : "-",
               row["max_ns"].is_number() ? fmt_ns(row["max_ns"].get<double>()) : "-",
               std::to_string(row["samples_total"].get<std::uint64_t>())});
    }
    if (!lat.empty()) text += "\n" + lat.render();
  }
  return text;
}

}  // namespace

int run_status(const CommonOptions& common, const StatusOptions& options) {
  DomainObserver observer(observer_options(common));
  StatusModel model(observer, options);
  CloseOnExit close_first{observer};
  namespace t = chorus::dds::topics;
  observer.subscribe(t::kEnvSpec, true, [&](const nlohmann::json& d, const SampleMeta& m) { model.on_env_spec(d, m); });
  observer.subscribe(t::kActorStatus, true, [&](const nlohmann::json& d, const SampleMeta& m) { model.on_actor(d, m); });
  observer.subscribe(t::kLearnerStatus, true,
                     [&](const nlohmann::json& d, const SampleMeta& m) { model.on_learner(d, m); });
  observer.subscribe(t::kParams, true, [&](const nlohmann::json& d, const SampleMeta& m) { model.on_params(d, m); });
  observer.subscribe(t::kRecorderStatus, true,
                     [&](const nlohmann::json& d, const SampleMeta& m) { model.on_recorder(d, m); });
  if (options.transport)
    observer.subscribe_statistics(transport_statistics_topics(), [&](const StatisticsSample& s) { model.on_statistics(s); });

  if (common.once) {
    // statistics writers publish a few samples per second per writer/reader pair: wait longer
    sleep_unless_stopped(common.duration > 0 ? common.duration : options.transport ? 6.0 : 3.0);
    nlohmann::json s = model.snapshot();
    s["domain"] = common.domain;
    if (common.json) std::cout << s.dump(2) << std::endl;
    else std::cout << render(s, common.domain, options);
    return 0;
  }
  const bool tty = ::isatty(STDOUT_FILENO);
  while (sleep_unless_stopped(options.period)) {
    nlohmann::json s = model.snapshot();
    s["domain"] = common.domain;
    if (common.json) std::cout << s.dump() << std::endl;
    else std::cout << (tty ? "\033[H\033[2J" : "\n") << render(s, common.domain, options) << std::flush;
  }
  return 0;
}

}  // namespace chorus::monitor
