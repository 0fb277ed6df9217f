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

/// Parsed documents, each with its file (or, for the services, with where it is).
using Documents = std::vector<std::pair<std::string, YAML::Node>>;

/// Every non-empty document of files argv[first..argc); a file that does not parse is reported.
Documents load_documents(int argc, char** argv, int first) {
  Documents docs;
  for (int i = first; i < argc; ++i) {
    try {
      for (const YAML::Node& doc : YAML::LoadAllFromFile(argv[i]))
        if (doc && !doc.IsNull()) docs.emplace_back(argv[i], doc);
    } catch (const YAML::Exception& e) {
      fail(argv[i], std::string("YAML: ") + e.what());
    }
  }
  return docs;
}

bool is_workload(const std::string& kind) { return kind == "Deployment" || kind == "StatefulSet"; }

/// --commands: a line per workload, its name and its first container's command and args.
void print_commands(const Documents& docs) {
  for (const auto& [file, doc] : docs) {
    if (!is_workload(text(doc["kind"]))) continue;
    const YAML::Node c = doc["spec"]["template"]["spec"]["containers"][0];
    std::string line = text(doc["metadata"]["name"]);
    for (const char* field : {"command", "args"})
      if (c[field])
        for (const auto& word : c[field]) line += "\t" + text(word);
    std::printf("%s\n", line.c_str());
  }
}

/// A workload's use of a ConfigMap or a Secret (for a Secret, maybe of one of its keys).
struct Use {
  std::string where, kind, name, key;
};

/// What the documents define and use, for the checks across documents.
struct Inventory {
  std::vector<YAML::Node> pod_labels;                    ///< one per workload
  std::set<std::string> config_maps;                     ///< names
  std::map<std::string, std::set<std::string>> secrets;  ///< name -> keys
  std::vector<Use> uses;
  Documents services;  ///< (where, document)
};

/// Checks that a pod has containers, each with a name and an image; notes the ConfigMaps of their envFrom.
void check_containers(const std::string& where, const YAML::Node& containers, std::vector<Use>& uses) {
  if (!containers || !containers.IsSequence() || containers.size() == 0) fail(where, "no containers");
  for (const auto& c : containers) {
    if (text(c["name"]).empty() || text(c["image"]).empty()) fail(where, "a container without name or image");
    if (c["envFrom"])
      for (const auto& e : c["envFrom"])
        if (e["configMapRef"]) uses.push_back({where, "ConfigMap", text(e["configMapRef"]["name"]), ""});
  }
}

/// Notes the Secrets (and their keys) a pod's volumes use.
void note_secret_volumes(const std::string& where, const YAML::Node& pod, std::vector<Use>& uses) {
  if (!pod["spec"]["volumes"]) return;
  for (const auto& v : pod["spec"]["volumes"]) {
    if (!v["secret"]) continue;
    const std::string secret = text(v["secret"]["secretName"]);
    uses.push_back({where, "Secret", secret, ""});
    if (v["secret"]["items"])
      for (const auto& item : v["secret"]["items"]) uses.push_back({where, "Secret", secret, text(item["key"])});
  }
}

/// Checks a Deployment or StatefulSet and notes its pod labels and what it uses.
void check_workload(const std::string& where, const YAML::Node& doc, Inventory& inventory) {
  const YAML::Node pod = doc["spec"]["template"];
  if (!labels_match(doc["spec"]["selector"]["matchLabels"], pod["metadata"]["labels"]))
    fail(where, "spec.selector.matchLabels do not match the pod template's labels");
  inventory.pod_labels.push_back(pod["metadata"]["labels"]);
  check_containers(where, pod["spec"]["containers"], inventory.uses);
  note_secret_volumes(where, pod, inventory.uses);
}

/// Checks what one document alone can show wrong and notes in `inventory` what it defines and uses.
void check_document(const std::string& file, const YAML::Node& doc, Inventory& inventory) {
  const std::string kind = text(doc["kind"]), name = text(doc["metadata"]["name"]);
  const std::string where = file + ": " + (kind.empty() ? "?" : kind) + "/" + (name.empty() ? "?" : name);
  if (text(doc["apiVersion"]).empty() || kind.empty() || name.empty()) {
    fail(where, "apiVersion, kind and metadata.name are required");
    return;
  }
  if (kind == "ConfigMap") inventory.config_maps.insert(name);
  if (kind == "Secret") {
    for (const char* field : {"data", "stringData"})
      if (doc[field])
        for (const auto& kv : doc[field]) inventory.secrets[name].insert(kv.first.as<std::string>());
    inventory.secrets[name];
  }
  if (kind == "Service") inventory.services.emplace_back(where, doc);
  if (is_workload(kind)) check_workload(where, doc, inventory);
}

/// Every Service with a selector selects some workload's pods, and each of its ports has port:.
void check_services(const Inventory& inventory) {
  for (const auto& [where, svc] : inventory.services) {
    if (svc["spec"]["selector"]) {
      bool selects = false;
      for (const auto& labels : inventory.pod_labels)
        selects = selects || labels_match(svc["spec"]["selector"], labels);
      if (!selects) fail(where, "selects no pod of these manifests");
    }
    if (svc["spec"]["ports"])
      for (const auto& p : svc["spec"]["ports"])
        if (!p["port"]) fail(where, "a port without port:");
  }
}

/// Every ConfigMap, Secret and Secret key used is defined.
void check_uses(const Inventory& inventory) {
  const auto& config_maps = inventory.config_maps;
  const auto& secrets = inventory.secrets;
  for (const auto& u : inventory.uses) {
    if (u.kind == "ConfigMap" && !config_maps.count(u.name)) fail(u.where, "uses undefined ConfigMap " + u.name);
    if (u.kind == "Secret" && !secrets.count(u.name)) fail(u.where, "uses undefined Secret " + u.name);
    if (u.kind == "Secret" && !u.key.empty() && secrets.count(u.name) && !secrets.at(u.name).count(u.key))
      fail(u.where, "uses key " + u.key + " that Secret " + u.name + " does not declare");
  }
}

}  // namespace

int main(int argc, char** argv) {
  const bool commands = argc > 1 && std::string(argv[1]) == "--commands";
  const int first = commands ? 2 : 1;
  if (argc <= first) {
    std::fprintf(stderr, "usage: chorus-check-manifests [--commands] FILE.yaml...\n");
    return 2;
  }
  const Documents docs = load_documents(argc, argv, first);
  if (commands) {
    print_commands(docs);
    return errors ? 1 : 0;
  }
  Inventory inventory;
  for (const auto& [file, doc] : docs) check_document(file, doc, inventory);
  check_services(inventory);
  check_uses(inventory);
  if (errors) return 1;
  std::printf("%zu manifests in %d files: ok (%zu workloads, %zu services, %zu config maps, %zu secrets)\n",
              docs.size(), argc - first, inventory.pod_labels.size(), inventory.services.size(),
              inventory.config_maps.size(), inventory.secrets.size());
  return 0;
}
