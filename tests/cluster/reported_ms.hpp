#pragma once
// The milliseconds a log line or error message reports ("silent for 412 ms"). Tests check with it
// that a timer fired after its whole time by the code's own measure: a lower bound, which load
// cannot break, where a wall-clock upper bound of the test's own would flake.
#include <chrono>
#include <string>
#include <string_view>

namespace amrvr::test {

// The whole number right after `before` in `text`, followed by " ms"; -1 ms when there is none.
inline std::chrono::milliseconds reported_ms(std::string_view text, std::string_view before) {
  const auto at = text.find(before);
  if (at == std::string_view::npos) return std::chrono::milliseconds{-1};
  const std::string_view rest = text.substr(at + before.size());
  const auto len = rest.find(" ms");
  if (len == 0 || len == std::string_view::npos || len > 12 ||
      rest.substr(0, len).find_first_not_of("0123456789") != std::string_view::npos)
    return std::chrono::milliseconds{-1};
  return std::chrono::milliseconds{std::stoll(std::string(rest.substr(0, len)))};
}

} // namespace amrvr::test
