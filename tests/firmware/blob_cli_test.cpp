// mqrbf export, inspect and verify as a user meets them: exit status, stdout, stderr,
// and the files they write (or do not write).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "cli_support.hpp"

namespace {

namespace fs = std::filesystem;

using mqrbf::testing::Outcome;
using mqrbf::testing::run_command;
using mqrbf::testing::slurp;

class BlobCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("mqrbf_blob_cli_" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    const std::string task = std::string(MQRBF_SOURCE_DIR) + "/examples/puma560.yaml";
    ASSERT_EQ(run("plan " + task + " --as-given -o " + path("hermite.plan.json")).status, 0);
    ASSERT_EQ(run("plan " + task + " --as-given --form paper -o " + path("paper.plan.json")).status, 0);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }

  static std::string path(const std::string& name) { return (*dir_ / name).string(); }

  static Outcome run(const std::string& arguments) { return run_command(std::string(MQRBF_TOOL) + " " + arguments, *dir_); }

  static void expect_one_line_error(const Outcome& r, int status, const std::string& mention) {
    EXPECT_EQ(r.status, status) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  }

  static fs::path* dir_;
};

fs::path* BlobCli::dir_ = nullptr;

TEST_F(BlobCli, ExportInspectVerifyAFloatBlob) {
  const Outcome exported = run("export " + path("hermite.plan.json") + " --format blob --scalar float -o " +
                               path("puma.mqt"));
  ASSERT_EQ(exported.status, 0) << exported.err;
  EXPECT_NE(exported.out.find("scalar float"), std::string::npos) << exported.out;
  const std::string bytes = slurp(path("puma.mqt"));
  ASSERT_GT(bytes.size(), 64u);
  EXPECT_EQ(bytes.substr(0, 4), "MQRB");

  const Outcome inspected = run("inspect " + path("puma.mqt"));
  ASSERT_EQ(inspected.status, 0) << inspected.err;
  for (const char* text : {"valid trajectory blob", "scalar float", "kernel mq", "form hermite", "6 joints",
                           "4 knots", "T = 9.0971 s"}) {
    EXPECT_NE(inspected.out.find(text), std::string::npos) << text << "\n" << inspected.out;
  }

  const Outcome verified = run("verify " + path("puma.mqt") + " --scalar float --plan " + path("hermite.plan.json"));
  EXPECT_EQ(verified.status, 0) << verified.err << verified.out;
  EXPECT_NE(verified.out.find("verdict: safe to run"), std::string::npos) << verified.out;
  EXPECT_NE(verified.out.find("q'''"), std::string::npos) << verified.out;
}

TEST_F(BlobCli, VerifyInAnotherFormatReportsItsError) {
  ASSERT_EQ(run("export " + path("hermite.plan.json") + " --scalar double -o " + path("double.mqt")).status, 0);
  const Outcome fixed = run("verify " + path("double.mqt") + " --scalar q10.21");
  EXPECT_EQ(fixed.status, 0) << fixed.out << fixed.err;
  EXPECT_NE(fixed.out.find("scalar q10.21"), std::string::npos) << fixed.out;
  // q8.23 (|x| < 256) holds every number of the PUMA plan (positions to 150 deg, limits
  // to 150): its evaluation, on 64-bit sums, is safe to run.
  const Outcome q8 = run("verify " + path("double.mqt") + " --scalar q8.23");
  EXPECT_EQ(q8.status, 0) << q8.out << q8.err;
  EXPECT_NE(q8.out.find("verdict: safe to run"), std::string::npos) << q8.out;
  // q7.24 (|x| < 128) cannot hold q4's velocity limit of 150: refused, naming it.
  const Outcome small = run("verify " + path("double.mqt") + " --scalar q7.24");
  EXPECT_EQ(small.status, 1) << small.out << small.err;
  EXPECT_NE(small.err.find("limits.velocity[3] = 150 does not fit q7.24"), std::string::npos) << small.err;
}

TEST_F(BlobCli, ExportHeaderHoldsTheBlobBytes) {
  ASSERT_EQ(run("export " + path("hermite.plan.json") + " --format blob --scalar float -o " + path("h.mqt")).status, 0);
  const Outcome r = run("export " + path("hermite.plan.json") + " --format header --scalar float --symbol kPuma -o " +
                        path("puma_blob.hpp"));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string header = slurp(path("puma_blob.hpp"));
  const std::string blob = slurp(path("h.mqt"));
  EXPECT_NE(header.find("alignas(8) inline constexpr std::byte kPuma[" + std::to_string(blob.size()) + "]"),
            std::string::npos)
      << header.substr(0, 400);
  EXPECT_NE(header.find("std::byte{0x4d}, std::byte{0x51}, std::byte{0x52}, std::byte{0x42}"), std::string::npos);
}

TEST_F(BlobCli, ExportRefusesFloatForThePaperFormAndSaysWhatWouldDo) {
  const Outcome r = run("export " + path("paper.plan.json") + " --scalar float -o " + path("paper.mqt"));
  expect_one_line_error(r, 1, "float refused: position error");
  EXPECT_NE(r.err.find("would do (--scalar "), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("paper.mqt")));
  EXPECT_EQ(run("export " + path("paper.plan.json") + " --scalar double -o " + path("paper.mqt")).status, 0);
}

TEST_F(BlobCli, BadInputs) {
  expect_one_line_error(run("export " + path("missing.plan.json") + " -o " + path("x.mqt")), 2, "missing.plan.json");
  expect_one_line_error(run("export " + path("hermite.plan.json") + " --format elf -o " + path("x.mqt")), 2,
                        "--format");
  expect_one_line_error(run("export " + path("hermite.plan.json") + " --scalar q9.9 -o " + path("x.mqt")), 2,
                        "--scalar: 'q9.9'");
  expect_one_line_error(run("export " + path("hermite.plan.json") + " --scalar half -o " + path("x.mqt")), 2,
                        "--scalar: 'half'");
  EXPECT_FALSE(fs::exists(path("x.mqt")));
  expect_one_line_error(run("inspect " + path("missing.mqt")), 2, "cannot open");
  // A plan is recognised as one (input_kind.hpp); a file of no known kind gets the parser's verdict.
  expect_one_line_error(run("inspect " + path("hermite.plan.json")), 2,
                        "this is a PLAN.json; `mqrbf inspect` takes a trajectory blob");
  std::ofstream(path("text.mqt")) << std::string(4096, 'x');  // long enough to reach the magic check
  expect_one_line_error(run("inspect " + path("text.mqt")), 2, "invalid blob: bad_magic");
  ASSERT_EQ(run("export " + path("hermite.plan.json") + " -o " + path("good.mqt")).status, 0);
  expect_one_line_error(run("verify " + path("good.mqt") + " --scalar q1.2"), 2, "--scalar");
}

TEST_F(BlobCli, CorruptedBlobIsRejectedWithTheParsersError) {
  ASSERT_EQ(run("export " + path("hermite.plan.json") + " -o " + path("corrupt.mqt")).status, 0);
  std::string bytes = slurp(path("corrupt.mqt"));
  bytes[200] = static_cast<char>(bytes[200] ^ 0x04);
  std::ofstream(path("corrupt.mqt"), std::ios::binary) << bytes;
  expect_one_line_error(run("inspect " + path("corrupt.mqt")), 2, "invalid blob: crc_mismatch");
  expect_one_line_error(run("verify " + path("corrupt.mqt")), 2, "invalid blob: crc_mismatch");
  std::ofstream(path("short.mqt"), std::ios::binary) << bytes.substr(0, 100);
  expect_one_line_error(run("inspect " + path("short.mqt")), 2, "invalid blob: truncated");
}

}  // namespace
