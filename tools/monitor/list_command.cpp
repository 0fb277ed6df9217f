#include <iostream>
#include <map>
#include <set>

#include "chorus/app/support.hpp"
#include "chorus/dds/bus.hpp"
#include "commands.hpp"
#include "text.hpp"

namespace chorus::monitor {
namespace {

bool is_chorus_topic(const std::string& topic) { return topic.rfind("chorus/", 0) == 0; }

using app::join;

/// The --system of a participant (its propagated property), empty for the unnamed system.
std::string system_of(const ParticipantInfo& p) {
  const auto it = p.properties.find(dds::partitions::kSystemProperty);
  return it == p.properties.end() ? std::string() : it->second;
}

/// "(unnamed)" or the name: how the listing shows a system.
std::string system_label(const std::string& system) { return system.empty() ? "(unnamed)" : system; }

nlohmann::json participant_json(const ParticipantInfo& p) {
  return {{"guid", p.guid},
          {"system", system_of(p)},
          {"name", p.name},
          {"vendor", p.vendor},
          {"alive", p.alive},
          {"gone_reason", p.gone_reason},
          {"host_id", p.host_id},
          {"same_host", p.same_host},
          {"pid", p.pid},
          {"pid_exact", p.pid_exact},
          {"process", p.process},
          {"host", p.host},
          {"user", p.user},
          {"locators", p.locators},
          {"properties", p.properties}};
}

/// Whether `list` counts endpoint `e`: alive, and on a chorus topic unless --all.
bool listed(const EndpointInfo& e, const ListOptions& options) {
  return e.alive && (options.all_topics || is_chorus_topic(e.topic));
}

/// A topic's types and the names of the participants that write and read it.
struct TopicSummary {
  std::set<std::string> types;
  std::vector<std::string> writers, readers;  // participant names
};

/// What `list` shows.
struct Listing {
  std::vector<ParticipantInfo> participants;    ///< the live ones (of --system)
  std::map<std::string, std::size_t> systems;   ///< system -> live participants
  std::vector<EndpointInfo> endpoints;          ///< of those participants
  std::map<std::string, TopicSummary> topics;   ///< every chorus topic, and the topics of listed endpoints
};

/// The listing of what `observer` has discovered. --system keeps that system's participants
/// only; without it every system is listed.
Listing collect(const DomainObserver& observer, const CommonOptions& common, const ListOptions& options) {
  Listing listing;
  std::set<std::string> shown;  // GUID prefixes of the participants listed
  for (const auto& p : observer.participants()) {
    if (!p.alive || (!common.system.empty() && system_of(p) != common.system)) continue;
    listing.participants.push_back(p);
    shown.insert(p.guid);
    ++listing.systems[system_of(p)];
  }
  for (const auto& e : observer.endpoints())
    if (shown.count(e.participant_guid)) listing.endpoints.push_back(e);
  for (const auto& topic : chorus_topic_names()) listing.topics[topic];
  for (const auto& e : listing.endpoints) {
    if (!listed(e, options)) continue;
    auto& t = listing.topics[e.topic];
    t.types.insert(e.type);
    (e.writer ? t.writers : t.readers).push_back(participant_name(observer, e.participant_guid));
  }
  return listing;
}

/// --json: the listing as one JSON document.
void print_json(const CommonOptions& common, const ListOptions& options, const Listing& listing) {
  nlohmann::json out = {{"domain", common.domain}, {"systems", nlohmann::json::array()},
                        {"participants", nlohmann::json::array()}, {"topics", nlohmann::json::array()}};
  for (const auto& [system, count] : listing.systems)
    out["systems"].push_back({{"name", system}, {"participants", count}});
  for (const auto& p : listing.participants) {
    nlohmann::json j = participant_json(p);
    j["writers"] = nlohmann::json::array();
    j["readers"] = nlohmann::json::array();
    for (const auto& e : listing.endpoints)
      if (e.participant_guid == p.guid && listed(e, options)) j[e.writer ? "writers" : "readers"].push_back(e.topic);
    out["participants"].push_back(j);
  }
  for (const auto& [name, t] : listing.topics) {
    out["topics"].push_back({{"name", name},
                             {"types", std::vector<std::string>(t.types.begin(), t.types.end())},
                             {"writer_count", t.writers.size()},
                             {"reader_count", t.readers.size()},
                             {"writers", t.writers},
                             {"readers", t.readers}});
  }
  std::cout << out.dump(2) << std::endl;
}

/// The table of the participants listed.
Table participant_table(const std::vector<ParticipantInfo>& participants) {
  Table pt({"PARTICIPANT", "SYSTEM", "GUID PREFIX", "HOST", "PID", "PROCESS", "LOCATORS"});
  for (const auto& p : participants) {
    std::string host = p.host.empty() ? (p.same_host ? "this host" : "host id " + std::to_string(p.host_id)) : p.host;
    pt.add({p.name, system_label(system_of(p)), p.guid, host, std::to_string(p.pid) + (p.pid_exact ? "" : "?"),
            p.process.empty() ? "-" : p.process, join(p.locators, " ")});
  }
  return pt;
}

/// The table of the topics: their types, writers and readers.
Table topic_table(const std::map<std::string, TopicSummary>& topics) {
  Table tt({"TOPIC", "TYPE", "WRITERS", "READERS"});
  for (const auto& [name, t] : topics) {
    const std::string type = t.types.empty() ? "-" : join(std::vector<std::string>(t.types.begin(), t.types.end()), ",");
    auto names = [](const std::vector<std::string>& v) {
      return std::to_string(v.size()) + (v.empty() ? "" : " (" + join(v, ", ") + ")");
    };
    tt.add({name, type, names(t.writers), names(t.readers)});
  }
  return tt;
}

/// The listing as text: a line of counts, then the participant and topic tables.
void print_tables(const CommonOptions& common, const Listing& listing) {
  std::vector<std::string> system_counts;
  for (const auto& [system, count] : listing.systems)
    system_counts.push_back(system_label(system) + " " + std::to_string(count));
  std::cout << "domain " << common.domain << ": " << listing.participants.size() << " participant(s); systems: "
            << (system_counts.empty() ? "none" : join(system_counts, ", ")) << "\n";
  std::cout << participant_table(listing.participants).render() << "\n";
  std::cout << topic_table(listing.topics).render();
}

}  // namespace

int run_list(const CommonOptions& common, const ListOptions& options) {
  DomainObserver observer(observer_options(common));
  sleep_unless_stopped(common.duration > 0 ? common.duration : 2.0);
  const Listing listing = collect(observer, common, options);
  if (common.json)
    print_json(common, options, listing);
  else
    print_tables(common, listing);
  return 0;
}

}  // namespace chorus::monitor
