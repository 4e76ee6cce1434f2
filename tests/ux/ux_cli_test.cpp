// sample, plot, export --format ros-yaml, pareto --plot and the API example, run as a
// user runs them: exit status, stdout, stderr, and the files they write, decoded.
#include <sys/wait.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "cli_support.hpp"
#include "tool_suite.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/plan_file.hpp"

namespace {

namespace fs = std::filesystem;

using mqrbf::testing::Outcome;
using mqrbf::testing::run_command;
using mqrbf::testing::slurp;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<double> numbers_of(const std::string& csv_line) {
  std::vector<double> values;
  std::stringstream in(csv_line);
  for (std::string field; std::getline(in, field, ',');) {
    double x = NAN;
    std::from_chars(field.data(), field.data() + field.size(), x);
    values.push_back(x);
  }
  return values;
}

std::uint32_t big_endian_u32(const std::string& bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
  return v;
}

class Ux : public mqrbf::testing::ToolSuite<Ux> {
 public:
  static constexpr const char* kName = "ux";

 protected:
  // These tests give paths in full and run the tool from the suite's directory.
  static Outcome execute(const std::string& command_line) { return run_command(command_line, suite_dir_); }
  static Outcome run(const std::string& arguments) { return execute(std::string(MQRBF_TOOL) + " " + arguments); }

  static void expect_bad_input(const Outcome& r, const std::string& mention) {
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_NE(r.err.find(mention), std::string::npos) << "expected '" << mention << "' in: " << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.rfind("mqrbf: ", 0), 0u) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
  }
  // Nothing at the output path, and no temporary left beside it.
  void expect_no_output(const fs::path& path) const {
    EXPECT_FALSE(fs::exists(path)) << path;
    for (const auto& entry : fs::directory_iterator(path.parent_path())) {
      EXPECT_EQ(entry.path().filename().string().find(path.filename().string()), std::string::npos) << entry.path();
    }
  }

  static void expect_png_of_size(const fs::path& path, std::uint32_t width, std::uint32_t height) {
    const std::string png = slurp(path);
    ASSERT_GE(png.size(), 33u) << path;
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_EQ(png.substr(12, 4), "IHDR");  // the first chunk, 13 bytes from offset 16
    EXPECT_EQ(big_endian_u32(png, 16), width);
    EXPECT_EQ(big_endian_u32(png, 20), height);
    EXPECT_GT(png.size(), 10'000u) << "too small to hold four panels of curves";
  }

};

// --- sample -------------------------------------------------------------------------

TEST_F(Ux, SampleWritesTheHeaderAndOneRowPerTick) {
  const Outcome r = run("sample " + plan().string() + " --rate 1000");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const std::vector<std::string> lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 1u + 9099u);  // t = 0 … 9.097 s, then T = 9.0971 s
  EXPECT_EQ(lines[0].rfind("t [s],q1 [deg],q1' [deg/s],q1'' [deg/s^2],q1''' [deg/s^3],q2 [deg]", 0), 0u);
  // The first row is the first waypoint at rest; the last row is at T = 9.0971 s.
  const std::vector<double> first = numbers_of(lines[1]);
  const double waypoint[6] = {-10, 20, 15, 150, 30, 120};
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(first[static_cast<std::size_t>(1 + 4 * j)], waypoint[j], 1e-9);
    EXPECT_NEAR(first[static_cast<std::size_t>(2 + 4 * j)], 0.0, 1e-9);
  }
  EXPECT_NEAR(numbers_of(lines.back())[0], 9.0971, 1e-12);  // T, where the motion ends

  const fs::path csv = dir_ / "puma.csv";
  ASSERT_EQ(run("sample " + plan().string() + " --rate 1000 -o " + csv.string()).status, 0);
  EXPECT_EQ(slurp(csv), r.out);
}

// A blob sampled by the firmware's evaluator in its own format, against the plan in double.
void expect_blob_samples_near_plan(const Outcome& from_blob, const Outcome& from_plan, double relative) {
  ASSERT_EQ(from_blob.status, 0) << from_blob.err;
  ASSERT_EQ(from_plan.status, 0) << from_plan.err;
  const std::vector<std::string> blob_lines = lines_of(from_blob.out);
  const std::vector<std::string> plan_lines = lines_of(from_plan.out);
  ASSERT_EQ(blob_lines.size(), plan_lines.size());
  EXPECT_EQ(blob_lines[0], plan_lines[0]);  // the plan's joints are q1 … q6, like a blob's
  for (std::size_t i = 1; i < blob_lines.size(); i += 50) {
    const std::vector<double> b = numbers_of(blob_lines[i]);
    const std::vector<double> p = numbers_of(plan_lines[i]);
    ASSERT_EQ(b.size(), p.size());
    EXPECT_EQ(b[0], p[0]);  // the same exact tick times
    for (std::size_t c = 1; c < b.size(); ++c) {
      EXPECT_NEAR(b[c], p[c], relative * (100.0 + std::abs(p[c]))) << i << "," << c;
    }
  }
}

TEST_F(Ux, SampleOfABlobIsTheFirmwaresEvaluationOfThePlan) {
  const Outcome from_plan = run("sample " + plan().string() + " --rate 500");
  for (const auto& [scalar, relative] : {std::pair{"double", 1e-11}, std::pair{"float", 1e-5}}) {
    const fs::path blob = dir_ / (std::string(scalar) + ".mqt");
    const Outcome exported = run("export " + plan().string() + " --scalar " + scalar + " -o " + blob.string());
    ASSERT_EQ(exported.status, 0) << exported.err;
    expect_blob_samples_near_plan(run("sample " + blob.string() + " --rate 500"), from_plan, relative);
  }
}

// A fixed-point blob (q<I>.<F>) sampled in its own format: near the plan, within 4096
// ulp of the format (mqrbf verify measures about 1000 for the PUMA plan in q10.21 and
// q31.32: the rounded weights and kernels of some thirty terms), and every number an
// exact multiple of 2^−F, which a double or float evaluation would not give.
TEST_F(Ux, SampleOfAFixedPointBlobIsTheFirmwaresEvaluationInThatFormat) {
  const Outcome from_plan = run("sample " + plan().string() + " --rate 500");
  for (const auto& [scalar, fraction_bits] : {std::pair{"q10.21", 21}, std::pair{"q31.32", 32}}) {
    SCOPED_TRACE(scalar);
    const fs::path blob = dir_ / (std::string(scalar) + ".mqt");
    const Outcome exported = run("export " + plan().string() + " --scalar " + scalar + " -o " + blob.string());
    ASSERT_EQ(exported.status, 0) << exported.err;
    const Outcome from_blob = run("sample " + blob.string() + " --rate 500");
    // expect_blob_samples_near_plan allows relative · (100 + |x|): 4096 ulp at x = 0.
    expect_blob_samples_near_plan(from_blob, from_plan, std::ldexp(4096.0, -fraction_bits) / 100.0);
    const std::vector<std::string> lines = lines_of(from_blob.out);
    for (std::size_t i = 1; i < lines.size(); i += 7) {
      const std::vector<double> values = numbers_of(lines[i]);
      for (std::size_t c = 1; c < values.size(); ++c) {
        const double raw = std::ldexp(values[c], fraction_bits);
        ASSERT_EQ(raw, std::floor(raw)) << "line " << i << " column " << c << ": " << values[c];
      }
    }
  }
}

TEST_F(Ux, SampleOfABlobNeedsAWholeNanosecondPeriod) {
  const fs::path blob = dir_ / "puma.mqt";
  ASSERT_EQ(run("export " + plan().string() + " --format blob --scalar double -o " + blob.string()).status, 0);
  expect_bad_input(run("sample " + blob.string() + " --rate 3"), "--rate");
}

// q29.2 is a valid blob the firmware evaluates, but not one of the formats the host
// tools are built for (parse_scalar refuses it, so it is encoded here directly).
TEST_F(Ux, SampleAndRunRefuseAFixedPointFormatTheHostDoesNotCover) {
  const mqrbf::planner::Result<mqrbf::planner::Plan> loaded = mqrbf::planner::load_plan(plan());
  ASSERT_TRUE(loaded) << loaded.error().message;
  const mqrbf::planner::Result<mqrbf::planner::BlobContents> contents = mqrbf::planner::blob_contents(
      loaded->trajectory, loaded->limits, {mqrbf::ScalarFormat::q32, 2});
  ASSERT_TRUE(contents) << contents.error().message;
  const mqrbf::planner::Result<std::vector<std::byte>> bytes = mqrbf::planner::encode_blob(*contents);
  ASSERT_TRUE(bytes) << bytes.error().message;
  const fs::path blob =
      write("q29.2.mqt", std::string(reinterpret_cast<const char*>(bytes->data()), bytes->size()));
  expect_bad_input(run("sample " + blob.string()), "q29.2.mqt: scalar format q29.2: the host samples double, float, q3.28");
  // Refused before the bus is opened: the interface need not exist.
  expect_bad_input(run("run " + blob.string() + " --iface mqrbf-none"),
                   "q29.2.mqt: scalar format q29.2: the host runs double, float, q3.28");
}

// A covered fixed-point format gets past the blob checks (evaluator, limits) to the bus.
TEST_F(Ux, RunTakesAFixedPointBlobAsFarAsTheBus) {
  const fs::path blob = dir_ / "q10.21.mqt";
  const Outcome exported = run("export " + plan().string() + " --scalar q10.21 -o " + blob.string());
  ASSERT_EQ(exported.status, 0) << exported.err;
  expect_bad_input(run("run " + blob.string() + " --iface mqrbf-none"), "mqrbf: --iface: ");
}

TEST_F(Ux, SampleBadInput) {
  expect_bad_input(run("sample " + (dir_ / "nope.json").string()), "nope.json: cannot open");
  expect_bad_input(run("sample " + write("broken.json", "{\"kernel\": ").string()), "broken.json: invalid JSON");
  expect_bad_input(run("sample " + write("empty.json", "").string()), "empty.json");
  // A blob's magic with nothing valid after it.
  expect_bad_input(run("sample " + write("bad.mqt", std::string("MQRB") + std::string(60, '\x01')).string()),
                   "bad.mqt: ");
  for (const char* rate : {"0", "-5", "1e12"}) expect_bad_input(run("sample " + plan().string() + " --rate " + rate), "--rate");
  expect_bad_input(run("sample " + plan().string() + " --rate fast"), "--rate");
  expect_bad_input(run("sample"), "input");
  const fs::path out = dir_ / "never.csv";
  expect_bad_input(run("sample " + plan().string() + " --rate 0 -o " + out.string()), "--rate");
  expect_no_output(out);
}

// --- plot ---------------------------------------------------------------------------

TEST_F(Ux, PlotDrawsAPngOfTheRequestedSize) {
  const fs::path png = dir_ / "puma.png";
  const Outcome r = run("plot " + plan().string() + " -o " + png.string() + " --size 800,1000");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.out.empty() && r.err.empty()) << r.out << r.err;
  expect_png_of_size(png, 800, 1000);
}

TEST_F(Ux, PlotSvgHasFourPanelsLimitsAndPeaks) {
  const fs::path svg = dir_ / "puma.svg";
  const Outcome r = run("plot " + plan().string() + " -o " + svg.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string text = slurp(svg);
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("</svg>"), std::string::npos);
  for (const char* label : {"position q [deg]", "velocity q' [deg/s]", "acceleration q'' [deg/s^2]",
                            "jerk q''' [deg/s^3]", "tightest limit: ", " % (|q'''| = ", "waypoints", "limits"}) {
    EXPECT_NE(text.find(label), std::string::npos) << label;
  }
  EXPECT_NE(text.find("stroke-dasharray"), std::string::npos) << "no dashed limit lines";
}

TEST_F(Ux, PlotOfAPlanWithoutLimitsSaysSo) {
  const fs::path unlimited = edited_plan("unlimited.json", [](auto& json) { json.erase("limits"); });
  const fs::path svg = dir_ / "unlimited.svg";
  const Outcome r = run("plot " + unlimited.string() + " -o " + svg.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string text = slurp(svg);
  EXPECT_NE(text.find("no limits in the plan"), std::string::npos);
  EXPECT_EQ(text.find("tightest limit"), std::string::npos);
  EXPECT_NE(text.find("largest |q'''|: "), std::string::npos);
}

TEST_F(Ux, PlotComparesPlansOfTheSameUnits) {
  const fs::path other = edited_plan("other.json", [](auto& json) { json["name"] = "other"; });
  const fs::path png = dir_ / "compare.png";
  const Outcome r = run("plot " + plan().string() + " --compare " + other.string() + " -o " + png.string() +
                        " --size 600,800");
  ASSERT_EQ(r.status, 0) << r.err;
  expect_png_of_size(png, 600, 800);

  const fs::path radians = edited_plan("radians.json", [](auto& json) { json["units"] = "rad"; });
  const fs::path refused = dir_ / "refused.png";
  expect_bad_input(run("plot " + plan().string() + " --compare " + radians.string() + " -o " + refused.string()),
                   "radians.json: units");
  expect_no_output(refused);
}

TEST_F(Ux, PlotBadInput) {
  const fs::path png = dir_ / "out.png";
  expect_bad_input(run("plot " + (dir_ / "nope.json").string() + " -o " + png.string()), "nope.json");
  expect_bad_input(run("plot " + write("broken.json", "[1, 2").string() + " -o " + png.string()), "broken.json");
  expect_bad_input(run("plot " + plan().string() + " -o " + (dir_ / "out.jpg").string()), "-o");
  expect_bad_input(run("plot " + plan().string() + " -o " + png.string() + " --size 800"), "--size");
  expect_bad_input(run("plot " + plan().string() + " -o " + png.string() + " --size 10,10"), "--size");
  expect_bad_input(run("plot " + plan().string() + " -o " + (dir_ / "no/such/dir/out.png").string()), "out.png");
  expect_no_output(png);
}

TEST_F(Ux, PlotWithoutGnuplotSaysWhatToInstall) {
  const fs::path png = dir_ / "out.png";
  expect_bad_input(execute("MQRBF_GNUPLOT=/nonexistent/gnuplot " + std::string(MQRBF_TOOL) + " plot " +
                           plan().string() + " -o " + png.string()),
                   "not found; plots need gnuplot (Debian package gnuplot-nox");
  expect_no_output(png);
  // A gnuplot that fails leaves no file either.
  expect_bad_input(execute("MQRBF_GNUPLOT=false " + std::string(MQRBF_TOOL) + " plot " + plan().string() + " -o " +
                           png.string()),
                   "false: failed (exit status 1)");
  expect_no_output(png);
}

TEST_F(Ux, ParetoPlotsTheFront) {
  const fs::path png = dir_ / "front.png";
  const fs::path csv = dir_ / "front.csv";
  const Outcome r = run("pareto " + example("puma560.yaml") + " --population 8 --generations 2 -q -o " + csv.string() +
                        " --plot " + png.string());
  ASSERT_EQ(r.status, 0) << r.err;
  expect_png_of_size(png, 1200, 800);
  EXPECT_TRUE(fs::exists(csv));
  // The image name is checked before the search runs.
  expect_bad_input(run("pareto " + example("puma560.yaml") + " -q --plot " + (dir_ / "front.gif").string()), "--plot");
}

// --- export --format ros-yaml -------------------------------------------------------

TEST_F(Ux, RosYamlLoadsAndMatchesSampleAtTheSameRate) {
  const fs::path yaml = dir_ / "puma.yaml";
  const Outcome r = run("export " + plan().string() + " --format ros-yaml --rate 200 -o " + yaml.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const Outcome sampled = run("sample " + plan().string() + " --rate 200");
  ASSERT_EQ(sampled.status, 0) << sampled.err;
  const std::vector<std::string> rows = lines_of(sampled.out);

  const YAML::Node root = YAML::LoadFile(yaml.string());
  const YAML::Node names = root["joint_names"];
  ASSERT_EQ(names.size(), 6u);
  EXPECT_EQ(names[5].as<std::string>(), "q6");
  const YAML::Node points = root["points"];
  // Every sample row is a point; the waypoints at the knots between them are points too.
  ASSERT_EQ(points.size() + 1, rows.size() + 2);  // knots 2 and 3 are off the 200 Hz grid
  const double radians = std::numbers::pi / 180.0;
  std::size_t next_row = 1;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::vector<double> row = numbers_of(rows[next_row]);
    const YAML::Node time = points[i]["time_from_start"];
    const double t = time["sec"].as<double>() + 1e-9 * time["nanosec"].as<double>();
    if (std::abs(t - row[0]) > 1e-9) continue;  // a knot between two ticks
    ++next_row;
    const char* keys[3] = {"positions", "velocities", "accelerations"};
    for (std::size_t k = 0; k < 3; ++k) {
      for (std::size_t j = 0; j < 6; ++j) {
        const double expected = row[1 + 4 * j + k] * radians;
        EXPECT_NEAR(points[i][keys[k]][j].as<double>(), expected, 1e-12 * (1.0 + std::abs(expected))) << i;
      }
    }
  }
  EXPECT_EQ(next_row, rows.size());
}

TEST_F(Ux, RosYamlBadInput) {
  const fs::path yaml = dir_ / "out.yaml";
  expect_bad_input(run("export " + plan().string() + " --format ros-yml -o " + yaml.string()), "--format");
  expect_bad_input(run("export " + plan().string() + " --format ros-yaml --rate 0 -o " + yaml.string()), "--rate");
  expect_bad_input(run("export " + (dir_ / "nope.json").string() + " --format ros-yaml -o " + yaml.string()),
                   "nope.json");
  expect_no_output(yaml);
}

// --- the C++ API example ------------------------------------------------------------

TEST_F(Ux, ApiExamplePlansToTheLastWaypoint) {
  const Outcome r = execute(MQRBF_API_EXAMPLE);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<std::string> lines = lines_of(r.out);
  ASSERT_GE(lines.size(), 3u) << r.out;
  EXPECT_EQ(lines[0].rfind("planned: T = 9.0971 s", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1], "samples: 9099 at 1000 Hz");  // every tick, and T
  // The last line is q(T): Table 4's last waypoint.
  std::stringstream last(lines.back().substr(lines.back().find("q =") + 3));
  const double waypoint[6] = {55, 35, 30, 10, 70, 25};
  for (const double expected : waypoint) {
    double q = NAN;
    last >> q;
    EXPECT_NEAR(q, expected, 1e-4);
  }
  EXPECT_NE(lines.back().find("t =  9.0971 s"), std::string::npos) << lines.back();
}

}  // namespace

// --- misspelt commands and flags ------------------------------------------------------

TEST_F(Ux, AMisspeltCommandOrFlagIsNamedWithWhatWasMeant) {
  expect_bad_input(run("halp"), "unknown command 'halp'");
  expect_bad_input(run("pln " + plan().string()), "unknown command 'pln', did you mean 'plan'?");
  expect_bad_input(run("frobnicate"), "unknown command 'frobnicate' (mqrbf --help");
  const std::string task = example("puma560.yaml");
  expect_bad_input(run("plan " + task + " --total-tme 9"),
                   "plan: unknown option '--total-tme', did you mean '--total-time'?");
  expect_bad_input(run("plan " + task + " --total-tme=9"), "did you mean '--total-time'?");
  expect_bad_input(run("sample " + plan().string() + " --xyzzy"), "sample: unknown option '--xyzzy' (mqrbf sample");
  expect_bad_input(run("verify " + plan().string() + " extra.json"), "verify: unexpected argument 'extra.json'");
}
