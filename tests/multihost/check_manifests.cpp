// chorus-check-manifests: parses Kubernetes manifests with yaml-cpp (no kubectl here) and checks
// what a typo would break: every document has apiVersion, kind and metadata.name; workloads'
// selectors match their pod labels and every container has a name and an image; Services
// select some workload; ConfigMaps, Secrets and Secret keys the pods use are defined.
// With --commands: prints each workload's first container's command and args instead, one
// per line as NAME<TAB>WORD<TAB>WORD... (for the test to run them with stub binaries).
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace {

int errors = 0;

void fail(const std::string& where, const std::string& what) {
  std::fprintf(stderr, "%s: %s\n", where.c_str(), what.c_str());
  ++errors;
}

std::string text(const YAML::Node& node) { return node && node.IsScalar() ? node.as<std::string>() : std::string(); }

bool labels_match(const YAML::Node& selector, const YAML::Node& labels) {
  if (!selector || !selector.IsMap() || selector.size() == 0) return false;
  for (const auto& kv : selector)
    if (!labels || !labels[kv.first.as<std::string>()] || text(labels[kv.first.as<std::string>()]) != text(kv.second))
      return false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const bool commands = argc > 1 && std::string(argv[1]) == "--commands";
  const int first = commands ? 2 : 1;
  if (argc <= first) {
    std::fprintf(stderr, "usage: chorus-check-manifests [--commands] FILE.yaml...\n");
    return 2;
  }
  std::vector<std::pair<std::string, YAML::Node>> docs;
  for (int i = first; i < argc; ++i) {
    try {
      for (const YAML::Node& doc : YAML::LoadAllFromFile(argv[i]))
        if (doc && !doc.IsNull()) docs.emplace_back(argv[i], doc);
    } catch (const YAML::Exception& e) {
      fail(argv[i], std::string("YAML: ") + e.what());
    }
  }
  if (commands) {
    for (const auto& [file, doc] : docs) {
      const std::string kind = text(doc["kind"]);
      if (kind != "Deployment" && kind != "StatefulSet") continue;
      const YAML::Node c = doc["spec"]["template"]["spec"]["containers"][0];
      std::string line = text(doc["metadata"]["name"]);
      for (const char* field : {"command", "args"})
        if (c[field])
          for (const auto& word : c[field]) line += "\t" + text(word);
      std::printf("%s\n", line.c_str());
    }
    return errors ? 1 : 0;
  }
  std::vector<YAML::Node> pod_labels;
  std::set<std::string> config_maps;
  std::map<std::string, std::set<std::string>> secrets;  // name -> keys
  struct Use {
    std::string where, kind, name, key;
  };
  std::vector<Use> uses;
  std::vector<std::pair<std::string, YAML::Node>> services;
  for (const auto& [file, doc] : docs) {
    const std::string kind = text(doc["kind"]), name = text(doc["metadata"]["name"]);
    const std::string where = file + ": " + (kind.empty() ? "?" : kind) + "/" + (name.empty() ? "?" : name);
    if (text(doc["apiVersion"]).empty() || kind.empty() || name.empty()) {
      fail(where, "apiVersion, kind and metadata.name are required");
      continue;
    }
    if (kind == "ConfigMap") config_maps.insert(name);
    if (kind == "Secret") {
      for (const char* field : {"data", "stringData"})
        if (doc[field])
          for (const auto& kv : doc[field]) secrets[name].insert(kv.first.as<std::string>());
      secrets[name];
    }
    if (kind == "Service") services.emplace_back(where, doc);
    if (kind != "Deployment" && kind != "StatefulSet") continue;
    const YAML::Node pod = doc["spec"]["template"];
    if (!labels_match(doc["spec"]["selector"]["matchLabels"], pod["metadata"]["labels"]))
      fail(where, "spec.selector.matchLabels do not match the pod template's labels");
    pod_labels.push_back(pod["metadata"]["labels"]);
    const YAML::Node containers = pod["spec"]["containers"];
    if (!containers || !containers.IsSequence() || containers.size() == 0) fail(where, "no containers");
    for (const auto& c : containers) {
      if (text(c["name"]).empty() || text(c["image"]).empty()) fail(where, "a container without name or image");
      if (c["envFrom"])
        for (const auto& e : c["envFrom"])
          if (e["configMapRef"]) uses.push_back({where, "ConfigMap", text(e["configMapRef"]["name"]), ""});
    }
    if (pod["spec"]["volumes"])
      for (const auto& v : pod["spec"]["volumes"]) {
        if (!v["secret"]) continue;
        const std::string secret = text(v["secret"]["secretName"]);
        uses.push_back({where, "Secret", secret, ""});
        if (v["secret"]["items"])
          for (const auto& item : v["secret"]["items"]) uses.push_back({where, "Secret", secret, text(item["key"])});
      }
  }
  for (const auto& [where, svc] : services) {
    if (svc["spec"]["selector"]) {
      bool selects = false;
      for (const auto& labels : pod_labels) selects = selects || labels_match(svc["spec"]["selector"], labels);
      if (!selects) fail(where, "selects no pod of these manifests");
    }
    if (svc["spec"]["ports"])
      for (const auto& p : svc["spec"]["ports"])
        if (!p["port"]) fail(where, "a port without port:");
  }
  for (const auto& u : uses) {
    if (u.kind == "ConfigMap" && !config_maps.count(u.name)) fail(u.where, "uses undefined ConfigMap " + u.name);
    if (u.kind == "Secret" && !secrets.count(u.name)) fail(u.where, "uses undefined Secret " + u.name);
    if (u.kind == "Secret" && !u.key.empty() && secrets.count(u.name) && !secrets[u.name].count(u.key))
      fail(u.where, "uses key " + u.key + " that Secret " + u.name + " does not declare");
  }
  if (errors) return 1;
  std::printf("%zu manifests in %d files: ok (%zu workloads, %zu services, %zu config maps, %zu secrets)\n",
              docs.size(), argc - first, pod_labels.size(), services.size(), config_maps.size(), secrets.size());
  return 0;
}
