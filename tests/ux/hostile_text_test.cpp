// Hostile but well-formed files, run as a user runs them: a plan, joint or task name that
// tries to end a string in the language it reaches (gnuplot, C++, CSV, YAML) and run
// something. Every such name must come out as text; nothing may run (no file appears).
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "cli_support.hpp"
#include "tool_suite.hpp"

namespace {

namespace fs = std::filesystem;

using mqrbf::testing::Outcome;
using mqrbf::testing::run_command;
using mqrbf::testing::slurp;

class HostileText : public mqrbf::testing::ToolSuite<HostileText> {
 public:
  static constexpr const char* kName = "hostile";

 protected:
  fs::path witness() const { return dir_ / "INJECTED"; }

  // Names that end gnuplot's string (or line) in every way there is, each followed by a
  // command that would create the witness file. (JSON and YAML hold Unicode only: bytes
  // that are not UTF-8 are tried in a file name.)
  std::vector<std::string> injections() const {
    const std::string touch = "touch " + witness().string();
    return {
        "x\nsystem '" + touch + "'\n#",
        "x'\nsystem '" + touch + "'\n#",
        "x\"\nsystem \"" + touch + "\"\n#",
        "x\\\nsystem '" + touch + "'",
        "x`" + touch + "`",
        "'`" + touch + "`'",
        "\"`" + touch + "`\"",
        "x\r\nsystem '" + touch + "'\r\n#",
        "x'; system '" + touch + "'; #",
        "x\"; system \"" + touch + "\"; #",
        "@x $x {^_@&~} system \x01\x1b[31m",
        "</title><script>system('x')</script> & <![CDATA[",
    };
  }

};

// The reproducer of issue 15: the name "x\nsystem 'touch INJECTED'\n#" as the plan's name.
TEST_F(HostileText, PlotDrawsTheReproducersNameAndRunsNothing) {
  const fs::path plan_file = edited_plan("injection.plan.json", [](auto& json) {
    json["name"] = "x\nsystem 'touch INJECTED'\n#";
  });
  const Outcome r = run("plot " + plan_file.string() + " -o out.svg");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "INJECTED"));
  const std::string svg = slurp(dir_ / "out.svg");
  EXPECT_NE(svg.find("x\\nsystem 'touch INJECTED'\\n#"), std::string::npos) << "the name is drawn as written";
  EXPECT_NE(svg.find("<title>x\\nsystem 'touch INJECTED'\\n#</title>"), std::string::npos) << "and titles the SVG";
}

TEST_F(HostileText, PlotDrawsHostilePlanJointAndFileNamesAndRunsNothing) {
  int index = 0;
  for (const std::string& name : injections()) {
    SCOPED_TRACE(name);
    const std::string tag = std::to_string(index++);
    const fs::path plan_file = edited_plan("plan" + tag + ".json", [&](auto& json) {
      json["name"] = name;
      json["joints"][1]["name"] = name;
    });
    // A file name is user text too (the key of --compare names each plan by its file).
    const fs::path other = dir_ / ("other" + tag + " \"`x`$(y)\xff.json");
    fs::copy_file(plan_file, other);
    for (const char* format : {".svg", ".png"}) {
      const std::string image = "out" + tag + format;
      const Outcome r = run("plot " + plan_file.string() + " --compare '" + other.string() + "' -o " + image);
      EXPECT_EQ(r.status, 0) << r.err;
      EXPECT_TRUE(fs::exists(dir_ / image));
      EXPECT_FALSE(fs::exists(witness()));
      fs::remove(witness());
    }
    const std::string svg = slurp(dir_ / ("out" + tag + ".svg"));
    EXPECT_NE(svg.find(name.find("system") != std::string::npos ? "system" : "touch"), std::string::npos)
        << "the name is drawn";
  }
}

TEST_F(HostileText, ParetoPlotDrawsAHostileTaskNameAndRunsNothing) {
  std::string task = slurp(example("puma560.yaml"));
  const std::size_t name_line = task.find("name:");
  ASSERT_NE(name_line, std::string::npos);
  int index = 0;
  for (const std::string& name : injections()) {
    SCOPED_TRACE(name);
    const std::string tag = std::to_string(index++);
    std::string yaml_name = "\"";
    for (const char c : name) {
      if (c == '\n') {
        yaml_name += "\\n";
      } else if (c == '\r') {
        yaml_name += "\\r";
      } else if (c == '\x01' || c == '\x1b') {
        yaml_name += c == '\x01' ? "\\x01" : "\\e";
      } else if (c == '"' || c == '\\') {
        yaml_name += std::string("\\") + c;
      } else {
        yaml_name += c;
      }
    }
    yaml_name += "\"";
    std::string hostile = task;
    hostile.replace(name_line, task.find('\n', name_line) - name_line, "name: " + yaml_name);
    const fs::path task_file = write("task" + tag + ".yaml", hostile);
    const Outcome r = run("pareto " + task_file.string() + " --population 8 --generations 2 -q -o front" + tag +
                          ".csv --plot front" + tag + ".svg");
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_FALSE(fs::exists(witness()));
    fs::remove(witness());
    EXPECT_NE(slurp(dir_ / ("front" + tag + ".svg")).find(name.find("system") != std::string::npos ? "system" : "touch"),
              std::string::npos)
        << "the name is drawn";
  }
}

// --- export --format header ---------------------------------------------------------

TEST_F(HostileText, HeaderSymbolMustBeACIdentifier) {
  for (const std::string symbol : {"not an identifier;", "int", "class", "2fast", "k-blob", "kBlob[1]; int x",
                                   "__reserved", "kBlob\n"}) {
    SCOPED_TRACE(symbol);
    const Outcome r = run("export " + plan().string() + " --format header --symbol '" + symbol + "' -o out.hpp");
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(r.err.rfind("mqrbf: --symbol: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find("is not a C/C++ identifier"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "out.hpp"));
  }
}

// A plan whose file name would end the header's comment (newline, backslash-newline) and
// inject code: the header still compiles, holds exactly the blob, and nothing injected.
TEST_F(HostileText, HeaderFromAHostileFileNameCompilesToTheBlob) {
  const fs::path hostile = dir_ / "p\"\\\n#error injected\n\\\nint injected = ;\n?\?=\xff.json";
  fs::copy_file(plan(), hostile);
  const std::string quoted = "'" + hostile.string() + "'";
  ASSERT_EQ(run("export " + quoted + " --format blob --scalar float -o blob.mqt").status, 0);
  const Outcome exported = run("export " + quoted + " --format header --scalar float --symbol kPuma -o puma_blob.hpp");
  ASSERT_EQ(exported.status, 0) << exported.err;
  std::ofstream(dir_ / "consumer.cpp") << "#include <cstdio>\n#include \"puma_blob.hpp\"\n"
                                          "int main() { std::fwrite(kPuma, 1, sizeof kPuma, stdout); }\n";
  const Outcome built = run_command("cd " + dir_.string() + " && " + std::string(MQRBF_CXX) +
                                        " -std=c++20 -Wall -Wextra -Werror -Wtrigraphs consumer.cpp -o consumer",
                                    dir_);
  ASSERT_EQ(built.status, 0) << built.err << slurp(dir_ / "puma_blob.hpp").substr(0, 400);
  const Outcome ran = run_command((dir_ / "consumer").string(), dir_);
  EXPECT_EQ(ran.status, 0);
  EXPECT_EQ(ran.out, slurp(dir_ / "blob.mqt"));
  // The name stays on the first line, inside its comment.
  const std::string header = slurp(dir_ / "puma_blob.hpp");
  const std::size_t second_line = header.find('\n') + 1;
  EXPECT_EQ(header.rfind("// Generated by `mqrbf export` from \"", 0), 0u) << header.substr(0, 300);
  EXPECT_EQ(header.find("injected", second_line), std::string::npos) << header.substr(0, 300);
  EXPECT_EQ(header.compare(second_line, 9, "// Parse "), 0) << header.substr(0, 300);
}

// --- CSV, YAML, JSON ------------------------------------------------------------------

// Joint names that break a naive CSV or YAML writer.
const std::vector<std::string> kHostileJoints = {
    "a,b", "say \"hi\"", "two\nlines", " padded ", "q'5", "- [x]: {y} # &z *w !t %u @v `s` \\ |"};

TEST_F(HostileText, SampleCsvHeaderHoldsHostileJointNamesAsFields) {
  const fs::path plan_file = edited_plan("joints.json", [](auto& json) {
    for (std::size_t j = 0; j < kHostileJoints.size(); ++j) json["joints"][j]["name"] = kHostileJoints[j];
  });
  const Outcome r = run("sample " + plan_file.string() + " --rate 100");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<std::vector<std::string>> records = mqrbf::testing::read_csv(r.out);
  ASSERT_EQ(records.size(), 1u + 911u);  // the header, then t = 0 … 9.09 s and T = 9.0971 s
  ASSERT_EQ(records[0].size(), 1u + 4u * 6u);
  for (std::size_t j = 0; j < kHostileJoints.size(); ++j) {
    EXPECT_EQ(records[0][1 + 4 * j], kHostileJoints[j] + " [deg]");
    EXPECT_EQ(records[0][4 + 4 * j], kHostileJoints[j] + "''' [deg/s^3]");
  }
  for (const auto& record : records) EXPECT_EQ(record.size(), records[0].size());
}

TEST_F(HostileText, RosYamlReadsBackHostileJointNames) {
  const fs::path plan_file = edited_plan("joints.json", [](auto& json) {
    for (std::size_t j = 0; j < kHostileJoints.size(); ++j) json["joints"][j]["name"] = kHostileJoints[j];
  });
  ASSERT_EQ(run("export " + plan_file.string() + " --format ros-yaml --rate 10 -o ros.yaml").status, 0);
  const YAML::Node root = YAML::LoadFile((dir_ / "ros.yaml").string());
  EXPECT_EQ(root["joint_names"].as<std::vector<std::string>>(), kHostileJoints);
}

TEST_F(HostileText, ParetoCsvHeaderHoldsHostileJointNamesAsFields) {
  std::string yaml_joints = "joints: [";
  for (const std::string& name : kHostileJoints) {
    yaml_joints += yaml_joints.back() == '[' ? "\"" : ", \"";
    for (const char c : name) {
      if (c == '\n') {
        yaml_joints += "\\n";
      } else {
        if (c == '"' || c == '\\') yaml_joints += '\\';
        yaml_joints += c;
      }
    }
    yaml_joints += "\"";
  }
  yaml_joints += "]";
  std::string task = slurp(example("puma560.yaml"));
  const std::size_t line = task.find("joints:");
  task.replace(line, task.find('\n', line) - line, yaml_joints);
  const fs::path task_file = write("joints.yaml", task);
  const Outcome r = run("pareto " + task_file.string() + " --population 8 --generations 2 -q -o front.csv");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<std::vector<std::string>> records = mqrbf::testing::read_csv(slurp(dir_ / "front.csv"));
  ASSERT_GE(records.size(), 2u);
  ASSERT_EQ(records[0].size(), 2u + 3u + 6u);  // T, JM, h_1 … h_3, sigma of each joint
  for (std::size_t j = 0; j < kHostileJoints.size(); ++j) EXPECT_EQ(records[0][5 + j], "sigma_" + kHostileJoints[j]);
  // And the front reads back for plan --front.
  const Outcome planned = run("plan " + task_file.string() + " --front front.csv --front-time 12 -o front.plan.json");
  EXPECT_EQ(planned.status, 0) << planned.err;
}

// YAML and JSON are Unicode: a task name that is not UTF-8 is refused at the task, not
// when the plan's JSON is written (nlohmann::json throws on such bytes).
TEST_F(HostileText, TaskTextThatIsNotUtf8IsRefused) {
  std::string task = slurp(example("puma560.yaml"));
  const std::size_t line = task.find("name:");
  task.replace(line, task.find('\n', line) - line, "name: \"bad \xff name\"");
  const fs::path task_file = write("bad.yaml", task);
  const Outcome r = run("plan " + task_file.string() + " --as-given -o bad.json");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("name: not UTF-8 text: 'bad \\xff name'"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "bad.json"));
}

TEST_F(HostileText, VerifyJsonOfAFileNameThatIsNotUtf8IsValidJson) {
  const fs::path odd = dir_ / "odd\xff\n.plan.json";
  fs::copy_file(plan(), odd);
  const Outcome r = run("verify '" + odd.string() + "' --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json report = nlohmann::json::parse(r.out);
  EXPECT_EQ(report["input"], odd.parent_path().string() + "/odd\xef\xbf\xbd\n.plan.json");
}

// --- huge numbers ----------------------------------------------------------------------

// The PUMA task with one waypoint replaced.
std::string puma_with_waypoint(const std::string& row) {
  std::string task = slurp(std::string(MQRBF_SOURCE_DIR) + "/examples/puma560.yaml");
  const std::string second = "  - [ 60, 50, 100, 100, 110, 60]";
  task.replace(task.find(second), second.size(), "  - " + row);
  return task;
}

// Waypoints of 1e300 overflow double: JM is inf. That is a failure (exit 1) naming the
// joint and the metric, never a table of inf or garbled digits.
TEST_F(HostileText, AnalyzeOfOverflowingWaypointsFailsNamingJointAndMetric) {
  const fs::path task = write("huge.yaml", puma_with_waypoint("[1e300, 50, 100, 100, 110, 60]"));
  for (const char* json : {"", " --json"}) {
    const Outcome r = run("analyze " + task.string() + json);
    EXPECT_EQ(r.status, 1) << r.err << r.out;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(r.err.rfind("mqrbf: " + task.string() + ": joint 'q1': j_rms is inf, not a finite number", 0), 0u)
        << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  }
}

// Huge but finite values: every report line is whole and ends in a newline.
TEST_F(HostileText, ReportLinesOfHugeValuesAreWhole) {
  const fs::path task = write("big.yaml", puma_with_waypoint("[1e30, 50, 100, 100, 110, 60]"));
  const Outcome r = run("analyze " + task.string());
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_FALSE(r.out.empty());
  EXPECT_EQ(r.out.back(), '\n');
  // q1's rows hold every column: 11 in the metrics table, a share of each limit in the other.
  int rows = 0;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("q1 ", 0) != 0) continue;
    std::istringstream fields(line);
    std::vector<std::string> words;
    for (std::string word; fields >> word;) words.push_back(word);
    if (rows++ == 0) {
      ASSERT_EQ(words.size(), 11u) << line;
      EXPECT_EQ(words[2], "1.000e+30") << line;  // q_max
    } else {
      EXPECT_EQ(words.size(), 7u) << line;  // three shares, each EXCEEDED
      EXPECT_EQ(words[6], "EXCEEDED") << line;
    }
  }
  EXPECT_EQ(rows, 2);
  // verify's table of a plan with such values: each line whole as well.
  const fs::path plan_file = edited_plan("big.plan.json", [](auto& json) {
    json["limits"]["velocity"][0] = 1e-300;
  });
  const Outcome verified = run("verify " + plan_file.string());
  EXPECT_EQ(verified.status, 1) << verified.err;
  const std::size_t row = verified.out.find("  q1        velocity");
  ASSERT_NE(row, std::string::npos) << verified.out;
  const std::string line = verified.out.substr(row, verified.out.find('\n', row) - row);
  EXPECT_NE(line.find("EXCEEDED"), std::string::npos) << line;
  EXPECT_GT(line.size(), 300u) << "a margin of -1e302 % written out in full: " << line;
}

}  // namespace
