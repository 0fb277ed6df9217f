#include <map>

#include "chorus/app/support.hpp"
#include "chorus/cli_options.hpp"
#include "launcher.hpp"

int main(int argc, char** argv) {
  std::string file;
  std::vector<std::string> sets;
  std::string domain;
  std::string out;
  std::string system;
  chorus::LaunchOptions options;

  CLI::App app{"Starts a chorus actor and its learners from a launch file, with prefixed logs and clean shutdown.",
               "chorus-launch"};
  app.add_option("file", file, "launch file (YAML), e.g. deploy/launch/maze-4tasks.yaml")->required();
  app.add_option("--set", sets, "override a launch-file variable: NAME=VALUE (repeatable)");
  app.add_option("--domain", domain, "DDS domain id for every process (same as --set domain=N)");
  app.add_option("--out", out, "output directory (same as --set out=DIR)");
  app.add_option("--system", system, "system name for every process (same as --set system=NAME)");
  app.add_option("--progress", options.progress_period, "print a progress table every S seconds (0 = off)")
      ->capture_default_str();
  app.add_option("--report", options.report, "write the exit report as JSON to this file");
  app.add_flag("--dry-run", options.dry_run, "print the resolved command lines and exit");

  return chorus::run_cli(app, argc, argv, [&] {
    std::map<std::string, std::string> overrides;
    for (const std::string& item : sets) {
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0) throw chorus::InputError("--set '" + item + "' is not NAME=VALUE");
      overrides[item.substr(0, eq)] = item.substr(eq + 1);
    }
    if (!domain.empty()) overrides["domain"] = domain;
    if (!out.empty()) overrides["out"] = out;
    if (!system.empty()) overrides["system"] = system;
    if (!(options.progress_period >= 0.0))
      throw chorus::InputError("--progress " + std::to_string(options.progress_period) + " must be >= 0 seconds");
    chorus::Launcher launcher(chorus::LaunchFile::load(file, overrides), options);
    return chorus::app::run_until_signalled(launcher);
  });
}
