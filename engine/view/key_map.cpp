#include "view/key_map.hpp"

#include <array>
#include <cstddef>
#include <cstdio>
#include <utility>

namespace amrvr::view {

namespace {

enum class InputDevice { Key, Button, Wheel };
enum class ShiftRule { Any, Without, With };

struct KeyBinding {
  InputDevice device = InputDevice::Key;
  int code = 0; // key or button code; unused for the wheel
  ShiftRule shift = ShiftRule::Any;
  ViewerAction action = ViewerAction::None; // None: past the row's last binding
};

// One line of the key list and the inputs it describes (at most six: "x y z" with and without
// Shift).
struct KeyMapRow {
  const char* keys;
  const char* what;
  std::array<KeyBinding, 6> bindings;
};

constexpr KeyBinding bind_key(int key, ViewerAction action, ShiftRule shift = ShiftRule::Any) {
  return {InputDevice::Key, key, shift, action};
}
constexpr KeyBinding bind_button(int button, ViewerAction action,
                                 ShiftRule shift = ShiftRule::Any) {
  return {InputDevice::Button, button, shift, action};
}
constexpr KeyBinding bind_wheel(ViewerAction action) {
  return {InputDevice::Wheel, 0, ShiftRule::Any, action};
}

// In key-list order; an input takes the first binding that matches it.
constexpr KeyMapRow kKeyMap[] = {
    {"left drag",
     "orbit around the look-at point",
     {bind_button(keys::kMouseLeft, ViewerAction::Orbit, ShiftRule::Without)}},
    {"right drag, shift+left drag",
     "pan",
     {bind_button(keys::kMouseRight, ViewerAction::Pan),
      bind_button(keys::kMouseLeft, ViewerAction::Pan, ShiftRule::With)}},
    {"middle drag, wheel",
     "zoom",
     {bind_button(keys::kMouseMiddle, ViewerAction::Zoom), bind_wheel(ViewerAction::Zoom)}},
    {"up/down arrows",
     "fly forward/back",
     {bind_key(keys::kUp, ViewerAction::FlyForward), bind_key(keys::kDown, ViewerAction::FlyBack)}},
    {"left/right arrows",
     "fly left/right",
     {bind_key(keys::kLeft, ViewerAction::FlyLeft),
      bind_key(keys::kRight, ViewerAction::FlyRight)}},
    {"page up/page down",
     "fly up/down",
     {bind_key(keys::kPageUp, ViewerAction::FlyUp),
      bind_key(keys::kPageDown, ViewerAction::FlyDown)}},
    {"r", "reset the view", {bind_key(keys::letter('r'), ViewerAction::ResetView)}},
    {"x y z",
     "look along -x, -y, -z (shift: +x, +y, +z)",
     {bind_key(keys::letter('x'), ViewerAction::LookAlongMinusX, ShiftRule::Without),
      bind_key(keys::letter('x'), ViewerAction::LookAlongPlusX, ShiftRule::With),
      bind_key(keys::letter('y'), ViewerAction::LookAlongMinusY, ShiftRule::Without),
      bind_key(keys::letter('y'), ViewerAction::LookAlongPlusY, ShiftRule::With),
      bind_key(keys::letter('z'), ViewerAction::LookAlongMinusZ, ShiftRule::Without),
      bind_key(keys::letter('z'), ViewerAction::LookAlongPlusZ, ShiftRule::With)}},
    // '+' is shift+'=' on the main keyboard (an unshifted '=' does nothing) or the keypad's +.
    {"+ / -",
     "still (max) level up/down (the transient level follows)",
     {bind_key(keys::kEqual, ViewerAction::StillLevelUp, ShiftRule::With),
      bind_key(keys::kKeypadAdd, ViewerAction::StillLevelUp),
      bind_key(keys::kMinus, ViewerAction::StillLevelDown),
      bind_key(keys::kKeypadSubtract, ViewerAction::StillLevelDown)}},
    {"t / shift+t",
     "next/previous transfer-function preset",
     {bind_key(keys::letter('t'), ViewerAction::NextTfPreset, ShiftRule::Without),
      bind_key(keys::letter('t'), ViewerAction::PreviousTfPreset, ShiftRule::With)}},
    {"] / [",
     "opacity x1.25 / /1.25 (presets)",
     {bind_key(keys::kRightBracket, ViewerAction::OpacityUp),
      bind_key(keys::kLeftBracket, ViewerAction::OpacityDown)}},
    {"m", "mode dvr -> emission -> mip", {bind_key(keys::letter('m'), ViewerAction::CycleMode)}},
    {"f",
     "target format rgba16f -> rgba8 -> rgba32f (Vulkan renderer)",
     {bind_key(keys::letter('f'), ViewerAction::CycleTarget)}},
    {"l",
     "sampling nearest <-> linear",
     {bind_key(keys::letter('l'), ViewerAction::ToggleSampling)}},
    {"g",
     "AMR grid overlay on/off",
     {bind_key(keys::letter('g'), ViewerAction::ToggleGridOverlay)}},
    {"v", "vsync on/off", {bind_key(keys::letter('v'), ViewerAction::ToggleVsync)}},
    {"s",
     "write a full-quality PNG of the view (view_NNN.png)",
     {bind_key(keys::letter('s'), ViewerAction::SavePng)}},
    {"c",
     "print the view as a scene file (`render --scene` reproduces it)",
     {bind_key(keys::letter('c'), ViewerAction::PrintScene)}},
    {"h", "print this list", {bind_key(keys::letter('h'), ViewerAction::PrintKeys)}},
    {"q, escape",
     "quit",
     {bind_key(keys::letter('q'), ViewerAction::Quit),
      bind_key(keys::kEscape, ViewerAction::Quit)}},
};

ViewerAction lookup(InputDevice device, int code, int mods) {
  const bool shift = (mods & keys::kModShift) != 0;
  for (const KeyMapRow& row : kKeyMap)
    for (const KeyBinding& b : row.bindings) {
      if (b.action == ViewerAction::None) break;
      if (b.device != device || (device != InputDevice::Wheel && b.code != code)) continue;
      if (b.shift == ShiftRule::Any || (b.shift == ShiftRule::With) == shift) return b.action;
    }
  return ViewerAction::None;
}

// Script key names other than letters and digits (view/input_script.hpp).
constexpr std::pair<std::string_view, int> kScriptKeyNames[] = {
    {"up", keys::kUp},
    {"down", keys::kDown},
    {"left", keys::kLeft},
    {"right", keys::kRight},
    {"pageup", keys::kPageUp},
    {"pagedown", keys::kPageDown},
    {"escape", keys::kEscape},
    {"plus", keys::kKeypadAdd}, // the one '+' that needs no Shift
    {"minus", keys::kMinus},
    {"leftbracket", keys::kLeftBracket},
    {"rightbracket", keys::kRightBracket},
    {"space", keys::kSpace},
    {"tab", keys::kTab},
};

} // namespace

ViewerAction key_action(int key, int mods) {
  return lookup(InputDevice::Key, key, mods);
}

ViewerAction button_action(int button, int mods) {
  return lookup(InputDevice::Button, button, mods);
}

ViewerAction wheel_action() {
  return lookup(InputDevice::Wheel, 0, 0);
}

std::string key_help() {
  std::string text = "amrvr view keys:\n";
  for (const KeyMapRow& row : kKeyMap) {
    const int n = std::snprintf(nullptr, 0, "  %-28s %s\n", row.keys, row.what);
    std::string line(static_cast<std::size_t>(n) + 1, '\0');
    std::snprintf(line.data(), line.size(), "  %-28s %s\n", row.keys, row.what);
    line.pop_back();
    text += line;
  }
  return text;
}

std::optional<int> script_key_code(std::string_view name) {
  if (name.size() == 1) {
    const char c = name[0];
    if (c >= 'a' && c <= 'z') return keys::letter(c);
    if (c >= '0' && c <= '9') return keys::digit(c);
  }
  for (const auto& [n, code] : kScriptKeyNames)
    if (n == name) return code;
  return std::nullopt;
}

int script_button_code(MouseButton button) {
  switch (button) {
  case MouseButton::Left:
    return keys::kMouseLeft;
  case MouseButton::Right:
    return keys::kMouseRight;
  case MouseButton::Middle:
    return keys::kMouseMiddle;
  }
  return keys::kMouseLeft;
}

} // namespace amrvr::view
