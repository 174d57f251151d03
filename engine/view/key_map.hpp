#pragma once
// The viewer's input map: which key or mouse button (with or without Shift) does what, as one
// table that both the viewer's handlers and the key list (`H`, printed at start) read, so the list
// cannot drift from what the keys do. The viewer looks up an input's action here and runs it; this
// file knows nothing of the viewer's state.
//
// Inputs are GLFW's own codes as plain ints (GLFW_KEY_*, GLFW_MOUSE_BUTTON_*, GLFW_MOD_SHIFT), so
// the window passes a callback's key straight through with no translation table to keep up, and
// the engine still does not include GLFW. GLFW documents these values as stable (printable keys
// are their US-layout ASCII upper case; the others are fixed numbers), and cmd_view.cpp, which
// includes GLFW, static_asserts every named constant below against GLFW's.
#include "view/input_script.hpp"

#include <optional>
#include <string>
#include <string_view>

namespace amrvr::view {

namespace keys {
inline constexpr int kSpace = 32;
inline constexpr int kMinus = 45;
inline constexpr int kEqual = 61;
inline constexpr int kLeftBracket = 91;
inline constexpr int kRightBracket = 93;
inline constexpr int kEscape = 256;
inline constexpr int kTab = 258;
inline constexpr int kRight = 262;
inline constexpr int kLeft = 263;
inline constexpr int kDown = 264;
inline constexpr int kUp = 265;
inline constexpr int kPageUp = 266;
inline constexpr int kPageDown = 267;
inline constexpr int kKeypadSubtract = 333;
inline constexpr int kKeypadAdd = 334;
// 'a'..'z' and '0'..'9': GLFW's codes are the ASCII upper case letter and the digit.
constexpr int letter(char lower) {
  return 'A' + (lower - 'a');
}
constexpr int digit(char d) {
  return d;
}

inline constexpr int kModShift = 0x0001; // GLFW_MOD_SHIFT; other modifier bits are ignored

inline constexpr int kMouseLeft = 0;
inline constexpr int kMouseRight = 1;
inline constexpr int kMouseMiddle = 2;
} // namespace keys

enum class ViewerAction {
  None, // no binding: the input does nothing
  // Mouse drags and the wheel.
  Orbit,
  Pan,
  Zoom,
  // Keys.
  FlyForward,
  FlyBack,
  FlyLeft,
  FlyRight,
  FlyUp,
  FlyDown,
  ResetView,
  LookAlongMinusX,
  LookAlongPlusX,
  LookAlongMinusY,
  LookAlongPlusY,
  LookAlongMinusZ,
  LookAlongPlusZ,
  StillLevelUp,
  StillLevelDown,
  NextTfPreset,
  PreviousTfPreset,
  OpacityUp,
  OpacityDown,
  CycleMode,
  CycleTarget,
  ToggleSampling,
  ToggleGridOverlay,
  ToggleVsync,
  SavePng,
  PrintScene,
  PrintKeys,
  Quit,
};

// The action of a key press (a GLFW key code and its modifier bits).
[[nodiscard]] ViewerAction key_action(int key, int mods);
// The drag a mouse button starts (Orbit, Pan or Zoom; None for other buttons).
[[nodiscard]] ViewerAction button_action(int button, int mods);
// The wheel's action.
[[nodiscard]] ViewerAction wheel_action();

// The key list as `H` prints it: "amrvr view keys:" and one line per row of the table.
[[nodiscard]] std::string key_help();

// The key code of an input script's key name (view/input_script.hpp: a lower-case letter or a
// digit, or up down left right pageup pagedown escape plus minus leftbracket rightbracket space
// tab); none for other names.
[[nodiscard]] std::optional<int> script_key_code(std::string_view name);
// The GLFW button code of a script's drag button.
[[nodiscard]] int script_button_code(MouseButton button);

} // namespace amrvr::view
