#pragma once
// A suite that runs the mqrbf tool as a user does: the PUMA task planned once per suite
// (--as-given, the task's own intervals, so in milliseconds), and a directory of its own
// for each test, from which the tool is run (a relative path the tool writes, or a
// `touch` a hostile name would run, lands there).

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"

namespace mqrbf::testing {

// Suite::kName names its scratch directory, so that suites run side by side apart.
template <typename Suite>
class ToolSuite : public ::testing::Test {
 protected:
  using Path = std::filesystem::path;

  static void SetUpTestSuite() {
    suite_dir_ = std::filesystem::temp_directory_path() /
                 (std::string("mqrbf_") + Suite::kName + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(suite_dir_);
    const Outcome r = run_in(suite_dir_, "plan " + example("puma560.yaml") + " --as-given -q -o " + plan().string());
    ASSERT_EQ(r.status, 0) << r.err;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(suite_dir_); }

  void SetUp() override {
    dir_ = suite_dir_ / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories(dir_);
  }

  static Outcome run_in(const Path& dir, const std::string& arguments) {
    return run_command("cd " + dir.string() + " && " + std::string(MQRBF_TOOL) + " " + arguments, dir);
  }
  Outcome run(const std::string& arguments) const { return run_in(dir_, arguments); }

  static std::string example(const std::string& name) { return std::string(MQRBF_SOURCE_DIR) + "/examples/" + name; }
  static Path plan() { return suite_dir_ / "puma.plan.json"; }

  Path write(const std::string& name, const std::string& text) const {
    const Path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  Path write_bytes(const std::string& name, const std::vector<std::byte>& bytes) const {
    const Path path = dir_ / name;
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    return path;
  }
  // The PUMA plan with a change to its JSON.
  template <typename Edit>
  Path edited_plan(const std::string& name, Edit edit) const {
    nlohmann::ordered_json json = nlohmann::ordered_json::parse(slurp(plan()));
    edit(json);
    return write(name, json.dump(2));
  }

  static inline Path suite_dir_;
  Path dir_;
};

}  // namespace mqrbf::testing
