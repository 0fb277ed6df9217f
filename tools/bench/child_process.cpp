#include "child_process.hpp"

#include <atomic>
#include <csignal>

namespace chorus::bench {
namespace {

std::atomic<bool> g_interrupted{false};

void on_signal(int) { g_interrupted.store(true); }

}  // namespace

void install_interrupt_handler() {
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
}

bool interrupted() { return g_interrupted.load(); }

void check_interrupted() {
  if (interrupted()) throw Interrupted();
}

void require_running(ChildProcess& child, const char* during) {
  if (const auto code = child.poll())
    throw std::runtime_error(child.name() + " exited with code " + std::to_string(*code) + " during " + during +
                             "; log tail:\n" + child.log_tail());
}

}  // namespace chorus::bench
