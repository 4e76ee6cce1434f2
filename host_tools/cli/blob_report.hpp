#pragma once
// What export, inspect and verify print about blobs and their verification.

#include <ostream>
#include <span>
#include <string>

#include "mqrbf/blob.hpp"
#include "mqrbf/planner/export.hpp"

namespace mqrbf::cli {

// A blob starts with its magic; commands that take a plan or a blob read anything
// else as PLAN.json.
bool looks_like_blob(std::span<const std::byte> bytes);

// "mqrbf: FILE: invalid blob: crc_mismatch (CRC-32 mismatch: the blob is corrupted)"
std::string invalid_blob_message(const std::string& path, Status status);

// The error table of a verification: the largest error of each derivative against
// double, and its share of the limit.
void print_error_table(std::ostream& out, const planner::VerifyReport& report, AngleUnits units);
// The error table, the peaks against the blob's limits, and the verdict.
void print_verify_report(std::ostream& out, const planner::VerifyReport& report, AngleUnits units);

// One line: why a format was refused ("position error 0.34 deg > 0.001 deg (joint 3)").
std::string refusal_reason(const planner::VerifyReport& report, AngleUnits units);

}  // namespace mqrbf::cli
