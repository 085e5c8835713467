// Copyright 2026 The Lunar Lander Service Authors.

#include "tests/support/promtool.h"

#include <stdio.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace lander::testing {

PromtoolVerdict PromtoolCheckMetrics(const std::string& exposition) {
  PromtoolVerdict verdict;
  std::string path = (std::filesystem::temp_directory_path() / "lander_scrape_XXXXXX").string();
  const int fd = ::mkstemp(path.data());
  if (fd < 0) {
    verdict.output = "could not create a temporary file for the scrape";
    return verdict;
  }
  ::close(fd);
  std::ofstream(path) << exposition;
  const std::string command = std::string(PROMTOOL_PATH) + " check metrics < " + path + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe != nullptr) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, pipe) != nullptr) verdict.output += buf;
    const int status = ::pclose(pipe);
    verdict.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  } else {
    verdict.output = "could not run " + command;
  }
  std::remove(path.c_str());
  return verdict;
}

}  // namespace lander::testing
