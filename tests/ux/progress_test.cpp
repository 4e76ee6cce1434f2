// Progress bars on a terminal (`script` gives the tool a pty): they fit the terminal's
// width, end their line when done so that what follows starts a line of its own, and
// say nothing about time left at 100 %.
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_support.hpp"

namespace {

namespace fs = std::filesystem;

using mqrbf::testing::Outcome;
using mqrbf::testing::run_command;

class ProgressBar : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("mqrbf_progress_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The tool's terminal transcript, run in the test's directory: `setup` (stty,
  // environment) runs first in the pty.
  Outcome on_terminal(const std::string& setup, const std::string& arguments) const {
    const std::string command = setup + " " + std::string(MQRBF_TOOL) + " " + arguments;
    return run_command("cd " + dir_.string() + " && script -qec '" + command + "' /dev/null", dir_);
  }

  // What the terminal shows on each line: text between carriage returns and line feeds,
  // the erase-to-end-of-line sequence removed.
  static std::vector<std::string> segments(std::string text) {
    for (std::size_t at; (at = text.find("\x1b[K")) != std::string::npos;) text.erase(at, 3);
    std::vector<std::string> out(1);
    for (const char c : text) {
      if (c == '\r' || c == '\n') {
        out.emplace_back();
      } else {
        out.back() += c;
      }
    }
    return out;
  }

  static std::string example(const std::string& name) { return std::string(MQRBF_SOURCE_DIR) + "/examples/" + name; }

  static std::string pareto() {
    return "pareto " + example("puma560.yaml") + " --population 8 --generations 30 -o front.csv";
  }

  // Every drawn bar fits in columns − 1 (no wrap), the bar at 100 % has no estimate, and
  // the line after the bar starts fresh.
  static void expect_bars_fit(const Outcome& r, std::size_t columns, const std::string& label) {
    int bars = 0;
    bool finished = false;
    for (const std::string& segment : segments(r.out)) {
      if (segment.rfind(label, 0) != 0) continue;
      ++bars;
      EXPECT_LT(segment.size(), columns) << segment;
      if (segment.find("100%") != std::string::npos) {
        finished = true;
        EXPECT_EQ(segment.find("left"), std::string::npos) << segment;
      }
    }
    EXPECT_GT(bars, 2) << r.out;
    EXPECT_TRUE(finished) << r.out;
  }

  fs::path dir_;
};

TEST_F(ProgressBar, FitsTheTerminalWidthFromTheTerminal) {
  for (const std::size_t columns : {50u, 30u, 120u}) {
    SCOPED_TRACE(columns);
    const Outcome r = on_terminal("stty cols " + std::to_string(columns) + ";", pareto());
    ASSERT_EQ(r.status, 0) << r.out;
    expect_bars_fit(r, columns, "NSGA-II");
  }
}

TEST_F(ProgressBar, FitsColumnsWhereTheTerminalHasNoSize) {
  // script's pty has no size when its own input is no terminal: $COLUMNS decides.
  const Outcome r = on_terminal("stty cols 0; COLUMNS=40", pareto());
  ASSERT_EQ(r.status, 0) << r.out;
  expect_bars_fit(r, 40, "NSGA-II");
}

TEST_F(ProgressBar, EndsItsLineBeforeTheSummary) {
  const Outcome r = on_terminal("stty cols 80;", pareto());
  ASSERT_EQ(r.status, 0) << r.out;
  const std::size_t summary = r.out.find("mqrbf: ");
  ASSERT_NE(summary, std::string::npos) << r.out;
  ASSERT_GT(summary, 0u);
  EXPECT_EQ(r.out[summary - 1], '\n') << r.out;
  EXPECT_EQ(r.out.find("~0.0 s left", r.out.rfind("100%")), std::string::npos) << r.out;
}

TEST_F(ProgressBar, VerifysBarFitsAndItsReportStartsALine) {
  ASSERT_EQ(run_command(std::string(MQRBF_TOOL) + " plan " + example("puma560.yaml") + " --as-given -o " +
                            (dir_ / "puma.plan.json").string(),
                        dir_)
                .status,
            0);
  // A 0.1 ms grid in 64-bit fixed point: long enough to draw.
  const Outcome r = on_terminal("stty cols 50;", "verify " + (dir_ / "puma.plan.json").string() +
                                                      " --scalar q31.32 --period 0.1ms");
  ASSERT_EQ(r.status, 0) << r.out;
  expect_bars_fit(r, 50, "verify");
  // The report's first line starts on a line of its own, after the finished bar.
  const std::size_t report = r.out.find("scalar q31.32");
  ASSERT_NE(report, std::string::npos) << r.out;
  EXPECT_EQ(r.out[report - 1], '\n') << r.out;
  EXPECT_LT(r.out.rfind("100%"), report) << r.out;
}

}  // namespace
