#pragma once
// Runs a program as a subprocess for end-to-end tests: stdout and stderr captured, the
// environment overridable, killed (and the test failed) after a timeout.
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace rfpt::test {

struct RunResult {
  int exit_code = -1;  // the exit status, or 128 + signal when the child was killed
  bool signaled = false;
  std::string out, err;
};

inline std::ostream& operator<<(std::ostream& os, const RunResult& r) {
  return os << "exit " << r.exit_code << (r.signaled ? " (signal)" : "") << "\n--- stdout ---\n"
            << r.out << "\n--- stderr ---\n"
            << r.err;
}

using Env = std::vector<std::pair<std::string, std::string>>;

// Runs argv[0] with argv; `env` entries override (or add to) the inherited environment.
// A run still going after `timeout_s` is killed (and reported as a signal).
RunResult run_process(const std::vector<std::string>& argv, const Env& env = {}, double timeout_s = 120.0);

// RFPT_BINARY with args.
inline RunResult run_rfpt(const std::vector<std::string>& args, const Env& env = {}, double timeout_s = 120.0) {
  std::vector<std::string> argv{RFPT_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv, env, timeout_s);
}

}  // namespace rfpt::test
