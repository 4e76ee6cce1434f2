#include "mqrbf/planner/verified_blob.hpp"

#include <utility>

namespace mqrbf::planner {

Result<VerifiedBlob> verified_blob(const Trajectory& trajectory, const SafetyExpectations& expectations,
                                   ScalarChoice scalar, const VerifyOptions& options) {
  Result<BlobContents> contents = blob_contents(trajectory, expectations.limits, scalar);
  if (!contents) return contents.error();
  Result<std::vector<std::byte>> bytes = encode_blob(*contents);
  if (!bytes) return bytes.error();
  BlobView view;
  if (const Status status = parse_blob(*bytes, view); !status.ok()) {
    // encode_blob writes what parse_blob reads: this is a defect, not a user's input.
    return Error{std::string("the encoded blob does not parse back: ") + to_string(status.code())};
  }
  Result<VerifyReport> numeric = verify_blob(view, trajectory, options);
  if (!numeric) return numeric.error();
  VerifiedBlob verified;
  verified.safety = check_safety(trajectory, expectations, {options.position_tolerance, options.derivative_tolerance},
                                 *numeric);
  verified.numeric = std::move(numeric).value();
  if (verified.numeric.within_tolerance() && verified.safety.safe()) verified.bytes = std::move(bytes).value();
  return verified;
}

Result<SafetyReport> certify_blob(const BlobView& blob, const VerifyOptions& options) {
  const BlobContents contents = decode_blob(blob);
  const Trajectory reference = trajectory_of(contents);
  Result<VerifyReport> numeric = verify_blob(blob, reference, options);
  if (!numeric) return numeric.error();
  SafetyExpectations expectations;
  expectations.limits = contents.limits;
  return check_safety(reference, expectations, {options.position_tolerance, options.derivative_tolerance}, *numeric);
}

}  // namespace mqrbf::planner
