#include "core/error.hpp"

#include <cstdio>
#include <cstdlib>

namespace amrvr {

void assertion_failed(const char* expr, const char* file, int line, const char* msg) {
  std::fprintf(stderr, "amrvr: internal error: assertion `%s` failed at %s:%d %s\n", expr, file,
               line, msg);
  std::fflush(stderr);
  std::abort();
}

} // namespace amrvr
