#pragma once
// Scripted input for viewer tests and demos (`amrvr view --input-script FILE`): events that the
// viewer feeds, at the frame they name, into the same handlers as real GLFW events, so a test
// exercises the real key and mouse code paths without an X input tool. One event per line,
// `#` starts a comment:
//   FRAME key NAME            a key press and release; NAME is a letter or digit, or one of
//                             up down left right pageup pagedown escape plus minus
//                             leftbracket rightbracket space; prefix "shift+" for Shift
//   FRAME drag BUTTON X0 Y0 X1 Y1 [STEPS]   BUTTON left|right|middle; press at (X0, Y0) in window
//                             pixels, STEPS cursor moves (default 8) to (X1, Y1), release
//   FRAME scroll DY           wheel steps (positive: away from the user, zooms in)
//   FRAME resize W H          asks the window system for a new window size
//   FRAME quit                closes the window
// FRAME is the frame number (0-based, the frame before which the event is delivered); lines must
// be in non-decreasing frame order.
#include <filesystem>
#include <string>
#include <vector>

namespace amrvr::view {

enum class InputKind { Key, Drag, Scroll, Resize, Quit };
enum class MouseButton { Left, Right, Middle };

struct InputEvent {
  int frame = 0;
  InputKind kind = InputKind::Key;
  std::string key;    // Key: the name, lower case, without "shift+"
  bool shift = false; // Key
  MouseButton button = MouseButton::Left;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int steps = 8;
  double scroll = 0;
  int width = 0, height = 0;
  int line = 0; // for messages
};

// DataError naming origin and line: "script.txt line 3: drag: expected BUTTON X0 Y0 X1 Y1".
[[nodiscard]] std::vector<InputEvent> parse_input_script(const std::string& text,
                                                         const std::string& origin);
[[nodiscard]] std::vector<InputEvent> read_input_script(const std::filesystem::path& path);

// The key names a script may use (for validation and the key list).
[[nodiscard]] bool is_script_key_name(const std::string& name);

} // namespace amrvr::view
