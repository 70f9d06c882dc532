#pragma once
// Errors a user can act on. Bad input and I/O failure throw charanim::Error; the CLI maps the
// code to its exit status and prints the message as one line on stderr.

#include <stdexcept>
#include <string>

namespace charanim {

// Exit codes of the command-line contract (README, "Exit codes").
enum class ErrorCode : int {
  internal = 1,            // a bug or an unexpected library failure
  usage = 2,               // bad option, bad value, output equal to input
  input = 3,               // unreadable or invalid input file
  nothing_to_animate = 4,  // no character found, nothing moves
};

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const noexcept { return code_; }
  int exit_code() const noexcept { return static_cast<int>(code_); }

 private:
  ErrorCode code_;
};

// Throws Error(ErrorCode::internal) naming the violated condition. For invariants only.
#define CHARANIM_ASSERT(condition)                                                         \
  do {                                                                                     \
    if (!(condition))                                                                      \
      throw ::charanim::Error(::charanim::ErrorCode::internal,                             \
                              std::string("internal error: ") + __FILE__ + ":" +           \
                                  std::to_string(__LINE__) + ": assertion '" #condition \
                                  "' failed");                                             \
  } while (false)

}  // namespace charanim
