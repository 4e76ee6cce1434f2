#pragma once
// Planner functions return Result<T>: a value, or an Error whose message is the one
// line a user sees ("examples/x.yaml:7: limits.jerk: expected 6 values, got 5") and
// whose code says what kind of failure it is, for a program to act on.
//
// The firmware returns mqrbf::Status (status.hpp) instead: a code and no text, since it
// has no heap. The host wraps a firmware Status into an Error with the status named
// (blob_report.hpp's invalid_blob_message, `run`'s messages); the two never mix.

#include <string>
#include <utility>
#include <variant>

namespace mqrbf::planner {

enum class ErrorCode {
  bad_input,        // the task, file or argument is invalid: fix the input
  infeasible,       // valid, but no trajectory meets the limits (at this T)
  ill_conditioned,  // the interpolation system is too ill-conditioned to trust at any σ tried
  solver_failure,   // the optimiser stopped without a usable result (budget, numerical failure)
};

struct Error {
  std::string message;
  ErrorCode code = ErrorCode::bad_input;
};

constexpr const char* to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::bad_input: return "bad input";
    case ErrorCode::infeasible: return "infeasible";
    case ErrorCode::ill_conditioned: return "ill-conditioned";
    case ErrorCode::solver_failure: return "solver failure";
  }
  return "unknown";
}

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}        // NOLINT(google-explicit-constructor)
  Result(Error error) : state_(std::move(error)) {}    // NOLINT(google-explicit-constructor)

  bool ok() const { return std::holds_alternative<T>(state_); }
  explicit operator bool() const { return ok(); }

  const T& value() const& { return std::get<T>(state_); }
  T& value() & { return std::get<T>(state_); }
  T&& value() && { return std::get<T>(std::move(state_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  const Error& error() const { return std::get<Error>(state_); }

 private:
  std::variant<T, Error> state_;
};

}  // namespace mqrbf::planner
