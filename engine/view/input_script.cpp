#include "view/input_script.hpp"

#include "core/error.hpp"
#include "view/key_map.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

namespace amrvr::view {

namespace {

bool parse_int(const std::string& s, int& out) {
  std::size_t used = 0;
  try {
    const long v = std::stol(s, &used);
    if (used != s.size() || v < -1000000 || v > 1000000) return false;
    out = static_cast<int>(v);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

bool parse_double(const std::string& s, double& out) {
  std::size_t used = 0;
  try {
    out = std::stod(s, &used);
    return used == s.size() && std::isfinite(out);
  } catch (const std::exception&) {
    return false;
  }
}

} // namespace

bool is_script_key_name(const std::string& name) {
  return script_key_code(name).has_value(); // the names are the key map's (view/key_map.hpp)
}

std::vector<InputEvent> parse_input_script(const std::string& text, const std::string& origin) {
  std::vector<InputEvent> events;
  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    if (const auto hash = raw.find('#'); hash != std::string::npos) raw.resize(hash);
    std::istringstream ls(raw);
    std::vector<std::string> w;
    for (std::string t; ls >> t;)
      w.push_back(t);
    if (w.empty()) continue;
    const std::string where = origin + " line " + std::to_string(line_no);
    InputEvent e;
    e.line = line_no;
    if (!parse_int(w[0], e.frame) || e.frame < 0)
      throw DataError(where + ": expected a frame number >= 0 first, got '" + w[0] + "'");
    if (!events.empty() && e.frame < events.back().frame)
      throw DataError(where + ": frame " + std::to_string(e.frame) + " comes after frame " +
                      std::to_string(events.back().frame) + " (events must be in frame order)");
    if (w.size() < 2)
      throw DataError(where + ": expected an event (key, drag, scroll, resize, quit)");
    const std::string& what = w[1];
    const std::size_t args = w.size() - 2;
    if (what == "key") {
      if (args != 1) throw DataError(where + ": key: expected one key name");
      std::string name = w[2];
      std::transform(name.begin(), name.end(), name.begin(),
                     [](unsigned char c) { return std::tolower(c); });
      if (name.rfind("shift+", 0) == 0) {
        e.shift = true;
        name = name.substr(6);
      }
      if (!is_script_key_name(name))
        throw DataError(where + ": key: unknown key name '" + w[2] + "'");
      e.kind = InputKind::Key;
      e.key = name;
    } else if (what == "drag") {
      if (args != 5 && args != 6)
        throw DataError(where + ": drag: expected BUTTON X0 Y0 X1 Y1 [STEPS]");
      e.kind = InputKind::Drag;
      if (w[2] == "left")
        e.button = MouseButton::Left;
      else if (w[2] == "right")
        e.button = MouseButton::Right;
      else if (w[2] == "middle")
        e.button = MouseButton::Middle;
      else
        throw DataError(where + ": drag: expected button left, right or middle, got '" + w[2] +
                        "'");
      if (!parse_double(w[3], e.x0) || !parse_double(w[4], e.y0) || !parse_double(w[5], e.x1) ||
          !parse_double(w[6], e.y1))
        throw DataError(where + ": drag: expected numbers for X0 Y0 X1 Y1");
      if (args == 6 && (!parse_int(w[7], e.steps) || e.steps < 1 || e.steps > 10000))
        throw DataError(where + ": drag: STEPS must be an integer in 1..10000, got '" + w[7] + "'");
    } else if (what == "scroll") {
      if (args != 1 || !parse_double(w[2], e.scroll))
        throw DataError(where + ": scroll: expected one number");
      e.kind = InputKind::Scroll;
    } else if (what == "resize") {
      if (args != 2 || !parse_int(w[2], e.width) || !parse_int(w[3], e.height) || e.width < 1 ||
          e.height < 1 || e.width > 16384 || e.height > 16384)
        throw DataError(where + ": resize: expected W H in 1..16384");
      e.kind = InputKind::Resize;
    } else if (what == "quit") {
      if (args != 0) throw DataError(where + ": quit takes no arguments");
      e.kind = InputKind::Quit;
    } else {
      throw DataError(where + ": unknown event '" + what +
                      "' (expected key, drag, scroll, resize, quit)");
    }
    events.push_back(e);
  }
  return events;
}

std::vector<InputEvent> read_input_script(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path.string() + ": cannot open input script");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_input_script(ss.str(), path.string());
}

} // namespace amrvr::view
