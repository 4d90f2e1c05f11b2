// tests/cli_support.hpp -- running the cakeflow binary from a test: exit code and stderr.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace cftest {

struct CliResult {
  int code;         // exit code (-1: killed)
  std::string err;  // what it wrote to stderr
};

// `cakeflow ARGS`, stdout discarded, stderr kept in CAKEFLOW_TEST_OUT/LOG_NAME; ENV: variable
// assignments for the child ("CAKEFLOW_DEVICE=host OMP_NUM_THREADS=1"), empty: the test's own.
inline CliResult run_cli(const std::string& args, const std::string& log_name,
                         const std::string& env = "")
{
  const std::string log = std::string(CAKEFLOW_TEST_OUT) + "/" + log_name;
  std::filesystem::create_directories(CAKEFLOW_TEST_OUT);
  const int status =
      std::system((env + " " + CAKEFLOW_BINARY + " " + args + " >/dev/null 2>" + log).c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

}  // namespace cftest
