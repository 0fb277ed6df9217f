// The launch-file parser: YAML, ${var} substitution, process entries (and their for_each
// templates) and the discovery-server entry.
#include <arpa/inet.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <regex>
#include <set>

#include "chorus/app/support.hpp"
#include "chorus/cli_options.hpp"
#include "chorus/data_dir.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/environment.hpp"
#include "launcher.hpp"

namespace chorus {
namespace {

/// Replaces every ${name} of `text` from `vars`; throws InputError for an unknown name.
std::string substitute(const std::string& text, const std::map<std::string, std::string>& vars,
                       const std::string& where) {
  static const std::regex pattern(R"(\$\{([A-Za-z_][A-Za-z0-9_]*)\})");
  std::string out;
  auto begin = std::sregex_iterator(text.begin(), text.end(), pattern);
  std::size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    const std::string name = (*it)[1];
    const auto found = vars.find(name);
    if (found == vars.end()) throw InputError(where + ": unknown variable ${" + name + "}");
    out += text.substr(last, static_cast<std::size_t>(it->position()) - last) + found->second;
    last = static_cast<std::size_t>(it->position() + it->length());
  }
  return out + text.substr(last);
}

/// "FILE:LINE" of `node` (just FILE when the node has no position).
std::string where_in(const std::string& path, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? path + ":" + std::to_string(mark.line + 1) : path;
}

/// Refuses keys of map `node` outside `allowed`, naming the key, its line and what is allowed.
void check_keys(const YAML::Node& node, const std::vector<std::string>& allowed, const std::string& path,
                const std::string& what) {
  for (const auto& item : node) {
    const std::string key = item.first.IsScalar() ? item.first.Scalar() : "?";
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string list;
    for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw InputError(where_in(path, item.first) + ": unknown key '" + key + "' in " + what + " (expected one of " +
                     list + ")");
  }
}

/// The scalar `node` (value of `key`) as a T; InputError naming file, line, key and value otherwise.
template <class T>
T scalar(const YAML::Node& node, const std::string& path, const std::string& key, const char* expected) {
  if (!node.IsScalar())
    throw InputError(where_in(path, node) + ": " + key + " must be " + expected + ", not a list or map");
  try {
    return node.as<T>();
  } catch (const YAML::BadConversion&) {
    throw InputError(where_in(path, node) + ": " + key + ": '" + node.Scalar() + "' is not " + expected);
  }
}

const std::vector<std::string> kFileKeys = {"name", "vars", "stop_timeout", "processes", "discovery_server"};
const std::vector<std::string> kProcessKeys = {"name",    "command",      "args",         "respawn",
                                               "max_respawns", "respawn_delay", "for_each"};

/// An integer field of the launch file in [lo, hi]; throws InputError naming `where`.
int parse_int_field(const std::string& text, const std::string& where, int lo, int hi) {
  const std::optional<long> value = parse_whole_integer(text);
  if (!value) throw InputError(where + ": '" + text + "' is not an integer");
  check_range(where + ":", static_cast<double>(*value), lo, hi);
  return static_cast<int>(*value);
}

const std::vector<std::string> kDiscoveryServerKeys = {"id", "address", "port", "ready_timeout", "command", "name"};

/// The `discovery_server:` entry; every field optional, ${var}s substituted; throws InputError
/// naming the file, line and field.
DiscoveryServerEntry parse_discovery_server(const YAML::Node& node, const std::map<std::string, std::string>& vars,
                                            const std::string& path) {
  if (!node.IsMap())
    throw InputError(where_in(path, node) + ": discovery_server must be a map (keys id, address, port, ...)");
  check_keys(node, kDiscoveryServerKeys, path, "discovery_server");
  DiscoveryServerEntry ds;
  std::string text, where;
  auto field = [&](const char* key) {
    if (!node[key]) return false;
    where = where_in(path, node[key]) + ": discovery_server." + key;
    text = substitute(scalar<std::string>(node[key], path, std::string("discovery_server.") + key, "a value"), vars,
                      where);
    return true;
  };
  if (field("id")) ds.id = parse_int_field(text, where, 0, 255);
  if (field("port")) ds.port = parse_int_field(text, where, 1, 65535);
  if (field("address")) {
    in_addr parsed{};
    if (::inet_pton(AF_INET, text.c_str(), &parsed) != 1)
      throw InputError(where + ": '" + text + "' is not an IPv4 address (e.g. 127.0.0.1 or 10.0.0.5)");
    ds.address = text;
  }
  if (field("ready_timeout")) {
    char* end = nullptr;
    ds.ready_timeout = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !(ds.ready_timeout > 0.0) || !std::isfinite(ds.ready_timeout))
      throw InputError(where + ": '" + text + "' must be a number of seconds > 0");
  }
  if (field("command")) {
    if (text.empty()) throw InputError(where + ": must not be empty");
    ds.command = text;
  }
  if (field("name")) {
    if (text.empty()) throw InputError(where + ": must not be empty");
    ds.name = text;
  }
  return ds;
}

/// The YAML of `path`; InputError naming the file (and line) when it cannot be read or parsed.
YAML::Node read_yaml(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path + ": cannot read the launch file");
  } catch (const YAML::ParserException& e) {
    throw InputError(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": " + e.what());
  }
}

/// The variables: built-ins, the file's `vars:`, then `overrides`, resolved against each other.
std::map<std::string, std::string> read_vars(const YAML::Node& root, const std::string& path, const std::string& name,
                                             const std::map<std::string, std::string>& overrides) {
  std::map<std::string, std::string> vars{{"bin", app::executable_dir()},
                                          {"data", find_data_dir().value_or("")},
                                          {"name", name},
                                          {"domain", "0"},
                                          {"system", ""},
                                          {"profiles", dds::default_profiles_file()},
                                          {"out", "out/" + name}};
  if (root["vars"]) {
    if (!root["vars"].IsMap()) throw InputError(where_in(path, root["vars"]) + ": vars must be a map NAME: VALUE");
    for (const auto& item : root["vars"]) {
      const std::string var = scalar<std::string>(item.first, path, "a variable name", "a string");
      vars[var] = scalar<std::string>(item.second, path, "vars." + var, "a string");
    }
  }
  for (const auto& [k, v] : overrides) vars[k] = v;
  // Variables may refer to each other (e.g. out: ${source}/out): resolve in a few passes.
  for (int pass = 0; pass < 4; ++pass)
    for (auto& [k, v] : vars) v = substitute(v, vars, path + ": vars." + k);
  return vars;
}

/// One process entry with the variables `vars`; throws InputError naming the file and line.
LaunchProcess parse_process(const YAML::Node& node, const std::string& path,
                            const std::map<std::string, std::string>& vars) {
  const std::string at = where_in(path, node);
  LaunchProcess p;
  p.name = substitute(scalar<std::string>(node["name"], path, "name", "a string"), vars, at + ": name");
  if (p.name.empty()) throw InputError(at + ": a process with an empty name");
  if (!node["command"]) throw InputError(at + ": process '" + p.name + "' has no 'command'");
  const std::string where = path + ": process " + p.name;
  p.command = substitute(scalar<std::string>(node["command"], path, "command", "a string"), vars, where);
  if (p.command.empty())
    throw InputError(where_in(path, node["command"]) + ": process '" + p.name + "' has an empty command");
  if (node["args"]) {
    if (!node["args"].IsSequence())
      throw InputError(where_in(path, node["args"]) + ": args of process '" + p.name + "' must be a list");
    for (const auto& arg : node["args"])
      p.args.push_back(substitute(scalar<std::string>(arg, path, "args", "a string"), vars, where));
  }
  if (node["respawn"]) p.respawn = scalar<bool>(node["respawn"], path, "respawn", "true or false");
  if (node["max_respawns"]) p.max_respawns = scalar<int>(node["max_respawns"], path, "max_respawns", "an integer");
  if (node["respawn_delay"])
    p.respawn_delay = scalar<double>(node["respawn_delay"], path, "respawn_delay", "a number of seconds");
  if (p.max_respawns < 0) throw InputError(where + ": max_respawns must be >= 0");
  if (!(p.respawn_delay >= 0.0 && std::isfinite(p.respawn_delay)))
    throw InputError(where + ": respawn_delay must be >= 0 seconds");
  return p;
}

/// The processes of one entry: itself, or with `for_each: {VAR: [a, b, ...]}` one process per
/// value, ${VAR} standing for the value in its name, command and args.
std::vector<LaunchProcess> expand_entry(const YAML::Node& node, const std::string& path,
                                        const std::map<std::string, std::string>& vars) {
  const std::string at = where_in(path, node);
  if (!node.IsMap()) throw InputError(at + ": a process is a map with 'name' and 'command'");
  check_keys(node, kProcessKeys, path, "a process");
  if (!node["name"]) throw InputError(at + ": a process without 'name'");
  const YAML::Node loop = node["for_each"];
  if (!loop) return {parse_process(node, path, vars)};
  const std::string where = where_in(path, loop) + ": for_each";
  if (!loop.IsMap() || loop.size() != 1 || !loop.begin()->second.IsSequence() || loop.begin()->second.size() == 0)
    throw InputError(where + " must be a map of one variable to a non-empty list, e.g. {task: [goal0, goal1]}");
  const std::string var = scalar<std::string>(loop.begin()->first, path, "for_each", "a variable name");
  std::vector<LaunchProcess> out;
  for (const auto& value : loop.begin()->second) {
    std::map<std::string, std::string> item_vars = vars;
    item_vars[var] = scalar<std::string>(value, path, "for_each." + var, "a string");
    out.push_back(parse_process(node, path, item_vars));
  }
  return out;
}

}  // namespace

LaunchProcess DiscoveryServerEntry::process() const {
  LaunchProcess p;
  p.name = name;
  p.command = command;
  p.args = {"-i", std::to_string(id), "-l", address, "-p", std::to_string(port)};
  return p;
}

LaunchFile LaunchFile::load(const std::string& path, const std::map<std::string, std::string>& overrides) {
  const YAML::Node root = read_yaml(path);
  if (!root.IsMap()) throw InputError(path + ": a launch file is a YAML map with a 'processes' list");
  LaunchFile file;
  try {
    check_keys(root, kFileKeys, path, "the launch file");
    file.name = root["name"] ? scalar<std::string>(root["name"], path, "name", "a string")
                             : std::filesystem::path(path).stem().string();
    file.vars = read_vars(root, path, file.name, overrides);
    dds::check_system_name(file.vars.at("system"));  // before any process starts
    if (root["stop_timeout"]) {
      file.stop_timeout = scalar<double>(root["stop_timeout"], path, "stop_timeout", "a number of seconds");
      if (!(file.stop_timeout > 0.0 && std::isfinite(file.stop_timeout)))
        throw InputError(where_in(path, root["stop_timeout"]) + ": stop_timeout must be > 0 seconds");
    }
    if (!root["processes"] || !root["processes"].IsSequence() || root["processes"].size() == 0)
      throw InputError(path + ": 'processes' must be a non-empty list");
    std::set<std::string> names;
    if (root["discovery_server"]) {
      file.discovery_server = parse_discovery_server(root["discovery_server"], file.vars, path);
      file.has_discovery_server = true;
      file.vars["discovery_server"] = file.discovery_server.locator();
      names.insert(file.discovery_server.name);
    }
    for (const auto& node : root["processes"])
      for (LaunchProcess& p : expand_entry(node, path, file.vars)) {
        if (!names.insert(p.name).second)
          throw InputError(where_in(path, node) + ": process name '" + p.name +
                           "' used twice (or by the discovery server)");
        file.processes.push_back(std::move(p));
      }
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": " + e.what());
  }
  return file;
}

}  // namespace chorus
