#pragma once
// Statistics the bench subcommands share.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace amrvr::app {

// The median of timed repeats (the upper middle one for an even count); 0 for none.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

} // namespace amrvr::app
