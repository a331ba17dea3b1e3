// Error types and the two checking macros of Lamina (after drake): LAMINA_REQUIRE throws on a
// caller's mistake with the offending values in the message; LAMINA_ASSERT aborts on a broken
// internal invariant, because continuing would be worse than stopping.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace lamina::core {

// The exit codes of every `lamina` command; main maps each Error to one of them in one place.
enum class ExitCode : int { kSuccess = 0, kRuntimeFailure = 1, kBadInput = 2 };

// The root of Lamina's errors. By default a caller's mistake: bad arguments, bad input files,
// bad configuration (exit 2). Every component's error type derives from it (VolumeError,
// RegistrationError, ScriptError, RecordingError, NdiError, TcpError, ...).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  virtual ExitCode exit_code() const noexcept { return ExitCode::kBadInput; }
};

// A caller's broken precondition: an argument out of range, a malformed value, a box outside
// the volume (exit 2). The DDS-free algorithm libraries throw it where the standard library
// would throw std::invalid_argument, so main needs no second mapping for them.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

// Something failed while running although the input was fine: a device, a link, a process
// (exit 1).
class RuntimeFailure : public Error {
 public:
  using Error::Error;
  ExitCode exit_code() const noexcept override { return ExitCode::kRuntimeFailure; }
};

// A component parameter that is missing, of the wrong type, or out of range. The message
// always names the component and the parameter.
class ParameterError : public Error {
 public:
  using Error::Error;
};

// A composition file that cannot be used (syntax, unknown component type, duplicate names).
class CompositionError : public Error {
 public:
  using Error::Error;
};

// A DDS entity that could not be created (bad profile name, incompatible QoS, no transport).
class DdsError : public Error {
 public:
  using Error::Error;
};

}  // namespace lamina::core

#define LAMINA_REQUIRE(cond, msg_stream)                    \
  do {                                                      \
    if (!(cond)) {                                          \
      std::ostringstream lamina_require_os;                 \
      lamina_require_os << msg_stream;                      \
      throw ::lamina::core::Error(lamina_require_os.str()); \
    }                                                       \
  } while (false)

#define LAMINA_ASSERT(cond)                                                                    \
  do {                                                                                         \
    if (!(cond)) {                                                                             \
      std::fprintf(stderr, "lamina: internal invariant broken: %s (%s:%d)\n", #cond, __FILE__, \
                   __LINE__);                                                                  \
      std::abort();                                                                            \
    }                                                                                          \
  } while (false)
