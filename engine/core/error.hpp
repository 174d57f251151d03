#pragma once
// The three kinds of failure (see docs/architecture.md):
//  1. bugs            -> AMRVR_ASSERT, kept in Release, names file and line, aborts;
//  2. the environment -> std::runtime_error with context (a Vulkan call, a missing file);
//  3. bad input       -> DataError / ProtocolError naming the place and expected vs actual.
// Only main() and a node's request loop catch.
#include <stdexcept>
#include <string>

namespace amrvr {

// Bad input data: an AMR file, a scene file, a transfer function.
class DataError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// A malformed or unexpected network message.
class ProtocolError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] void assertion_failed(const char* expr, const char* file, int line, const char* msg);

} // namespace amrvr

#define AMRVR_ASSERT(cond)                                                                         \
  do {                                                                                             \
    if (!(cond)) ::amrvr::assertion_failed(#cond, __FILE__, __LINE__, "");                         \
  } while (0)
#define AMRVR_ASSERT_MSG(cond, msg)                                                                \
  do {                                                                                             \
    if (!(cond)) ::amrvr::assertion_failed(#cond, __FILE__, __LINE__, (msg));                      \
  } while (0)
