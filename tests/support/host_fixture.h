// Test support: a log that fails the test on any warning or error, the build's plugins, and
// scratch folders. Every plugin test uses it (STYLE.md: "a fixture that fails on any host
// error or warning").
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "core/plugin_registry.h"
#include "priorlab/abi.h"

namespace priorlab::testkit {

class FailOnWarningLog : public Log {
 public:
  void write(LogLevel level, const std::string& source, const std::string& message) override {
    if (level >= LogLevel::warning)
      ADD_FAILURE() << "host " << (level == LogLevel::error ? "error" : "warning") << " from " << source
                    << ": " << message;
  }
};

// The build's plugins, loaded with no error allowed.
inline void load_build_plugins(PluginRegistry& registry) {
  registry.load_directories({PRIORLAB_BUILD_PLUGIN_DIR});
  for (const auto& e : registry.errors()) ADD_FAILURE() << "plugin load error: " << e;
}

inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path dir = std::filesystem::path(PRIORLAB_TEST_BINARY_DIR) / "test_scratch" /
                              (std::string(info->test_suite_name()) + "." + info->name() + "." + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace priorlab::testkit
