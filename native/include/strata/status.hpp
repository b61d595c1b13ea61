// Strata core: the one error convention of the native code.
//
// Bad *data* (a mesh with NaNs, an image that cannot be read, a size that does not fit in
// memory) is a returned Status with a message a user can act on. Programmer mistakes are
// asserts. No exception leaves a public function: the binding turns a failed Status into
// strata.Error, and a native crash inside Blender would kill the user's unsaved scene.
#pragma once

#include <string>
#include <utility>

namespace strata {

enum class StatusCode {
  ok = 0,
  invalid_input,   // the data is wrong: names what and where
  out_of_memory,   // a size was refused before allocating, or an allocation failed
  io_error,        // a file could not be read or written
  cancelled,       // the user pressed Esc (Progress::cancel)
};

class Status {
public:
  Status() = default;
  static Status invalid(std::string message) { return {StatusCode::invalid_input, std::move(message)}; }
  static Status memory(std::string message) { return {StatusCode::out_of_memory, std::move(message)}; }
  static Status io(std::string message) { return {StatusCode::io_error, std::move(message)}; }
  static Status cancelled() { return {StatusCode::cancelled, "cancelled by the user"}; }

  bool ok() const { return code_ == StatusCode::ok; }
  explicit operator bool() const { return ok(); }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // the same failure with `context` in front of its message ("layers[1] ('Coating').base_color: ")
  Status prefixed(const std::string& context) const { return ok() ? *this : Status(code_, context + message_); }

private:
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  StatusCode code_ = StatusCode::ok;
  std::string message_;
};

// evaluate an expression returning Status; return it from the caller when it failed
#define STRATA_TRY(expr) STRATA_TRY_IMPL(expr, STRATA_CONCAT(strata_status_, __LINE__))
#define STRATA_CONCAT(a, b) STRATA_CONCAT_IMPL(a, b)
#define STRATA_CONCAT_IMPL(a, b) a##b
#define STRATA_TRY_IMPL(expr, name)          \
  do {                                       \
    ::strata::Status name = (expr);          \
    if (!name.ok()) return name;             \
  } while (0)

}  // namespace strata
