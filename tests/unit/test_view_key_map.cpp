// view::key_map: the viewer's keys and mouse buttons as one table of actions, which also writes
// the key list (H), without a window. Key codes are GLFW's (cmd_view.cpp static_asserts them).
#include "view/input_script.hpp"
#include "view/key_map.hpp"

#include <doctest/doctest.h>

#include <set>
#include <string>

namespace view = amrvr::view;
using view::ViewerAction;

namespace {

constexpr int kKeyMapShift = view::keys::kModShift;
constexpr int kKeyMapControl = 0x0002; // GLFW_MOD_CONTROL: not part of any binding

int letter_key(char lower) {
  return view::keys::letter(lower);
}

} // namespace

TEST_CASE("viewer key map: the key list is the one `H` has always printed, byte for byte") {
  // The text as print_keys() printed it from its own table before the key map existed.
  const std::string expected =
      "amrvr view keys:\n"
      "  left drag                    orbit around the look-at point\n"
      "  right drag, shift+left drag  pan\n"
      "  middle drag, wheel           zoom\n"
      "  up/down arrows               fly forward/back\n"
      "  left/right arrows            fly left/right\n"
      "  page up/page down            fly up/down\n"
      "  r                            reset the view\n"
      "  x y z                        look along -x, -y, -z (shift: +x, +y, +z)\n"
      "  + / -                        still (max) level up/down (the transient level follows)\n"
      "  t / shift+t                  next/previous transfer-function preset\n"
      "  ] / [                        opacity x1.25 / /1.25 (presets)\n"
      "  m                            mode dvr -> emission -> mip\n"
      "  f                            target format rgba16f -> rgba8 -> rgba32f (Vulkan renderer)\n"
      "  l                            sampling nearest <-> linear\n"
      "  g                            AMR grid overlay on/off\n"
      "  v                            vsync on/off\n"
      "  s                            write a full-quality PNG of the view (view_NNN.png)\n"
      "  c                            print the view as a scene file (`render --scene` reproduces "
      "it)\n"
      "  h                            print this list\n"
      "  q, escape                    quit\n";
  CHECK(view::key_help() == expected);
}

TEST_CASE("viewer key map: keys map to their actions, with Shift only where a key has two") {
  CHECK(view::key_action(view::keys::kUp, 0) == ViewerAction::FlyForward);
  CHECK(view::key_action(view::keys::kDown, kKeyMapShift) == ViewerAction::FlyBack);
  CHECK(view::key_action(view::keys::kLeft, 0) == ViewerAction::FlyLeft);
  CHECK(view::key_action(view::keys::kRight, 0) == ViewerAction::FlyRight);
  CHECK(view::key_action(view::keys::kPageUp, 0) == ViewerAction::FlyUp);
  CHECK(view::key_action(view::keys::kPageDown, 0) == ViewerAction::FlyDown);
  CHECK(view::key_action(letter_key('r'), kKeyMapShift) == ViewerAction::ResetView);
  CHECK(view::key_action(letter_key('x'), 0) == ViewerAction::LookAlongMinusX);
  CHECK(view::key_action(letter_key('x'), kKeyMapShift) == ViewerAction::LookAlongPlusX);
  CHECK(view::key_action(letter_key('y'), 0) == ViewerAction::LookAlongMinusY);
  CHECK(view::key_action(letter_key('y'), kKeyMapShift) == ViewerAction::LookAlongPlusY);
  CHECK(view::key_action(letter_key('z'), 0) == ViewerAction::LookAlongMinusZ);
  CHECK(view::key_action(letter_key('z'), kKeyMapShift | kKeyMapControl) ==
        ViewerAction::LookAlongPlusZ);
  // '+' is shift+'=' or the keypad's; an unshifted '=' does nothing.
  CHECK(view::key_action(view::keys::kEqual, 0) == ViewerAction::None);
  CHECK(view::key_action(view::keys::kEqual, kKeyMapShift) == ViewerAction::StillLevelUp);
  CHECK(view::key_action(view::keys::kKeypadAdd, 0) == ViewerAction::StillLevelUp);
  CHECK(view::key_action(view::keys::kMinus, 0) == ViewerAction::StillLevelDown);
  CHECK(view::key_action(view::keys::kKeypadSubtract, kKeyMapShift) ==
        ViewerAction::StillLevelDown);
  CHECK(view::key_action(letter_key('t'), 0) == ViewerAction::NextTfPreset);
  CHECK(view::key_action(letter_key('t'), kKeyMapShift) == ViewerAction::PreviousTfPreset);
  CHECK(view::key_action(view::keys::kRightBracket, 0) == ViewerAction::OpacityUp);
  CHECK(view::key_action(view::keys::kLeftBracket, 0) == ViewerAction::OpacityDown);
  CHECK(view::key_action(letter_key('m'), 0) == ViewerAction::CycleMode);
  CHECK(view::key_action(letter_key('f'), 0) == ViewerAction::CycleTarget);
  CHECK(view::key_action(letter_key('l'), 0) == ViewerAction::ToggleSampling);
  CHECK(view::key_action(letter_key('g'), 0) == ViewerAction::ToggleGridOverlay);
  CHECK(view::key_action(letter_key('v'), 0) == ViewerAction::ToggleVsync);
  CHECK(view::key_action(letter_key('s'), 0) == ViewerAction::SavePng);
  CHECK(view::key_action(letter_key('c'), 0) == ViewerAction::PrintScene);
  CHECK(view::key_action(letter_key('h'), 0) == ViewerAction::PrintKeys);
  CHECK(view::key_action(letter_key('q'), kKeyMapControl) == ViewerAction::Quit);
  CHECK(view::key_action(view::keys::kEscape, 0) == ViewerAction::Quit);
  CHECK(view::key_action(letter_key('k'), 0) == ViewerAction::None);
  CHECK(view::key_action(view::keys::kSpace, 0) == ViewerAction::None);
  CHECK(view::key_action(0, 0) == ViewerAction::None);
}

TEST_CASE("viewer key map: mouse buttons start orbit, pan or zoom, and the wheel zooms") {
  CHECK(view::button_action(view::keys::kMouseLeft, 0) == ViewerAction::Orbit);
  CHECK(view::button_action(view::keys::kMouseLeft, kKeyMapShift) == ViewerAction::Pan);
  CHECK(view::button_action(view::keys::kMouseRight, 0) == ViewerAction::Pan);
  CHECK(view::button_action(view::keys::kMouseRight, kKeyMapShift) == ViewerAction::Pan);
  CHECK(view::button_action(view::keys::kMouseMiddle, 0) == ViewerAction::Zoom);
  CHECK(view::button_action(3, 0) == ViewerAction::None);
  CHECK(view::button_action(letter_key('a'), 0) == ViewerAction::None);
  CHECK(view::wheel_action() == ViewerAction::Zoom);
}

TEST_CASE("viewer key map: every key action has a key, and only key actions do") {
  std::set<ViewerAction> reached;
  for (int code = 0; code <= 400; ++code)
    for (int mods : {0, kKeyMapShift})
      reached.insert(view::key_action(code, mods));
  for (int a = static_cast<int>(ViewerAction::FlyForward);
       a <= static_cast<int>(ViewerAction::Quit); ++a) {
    CAPTURE(a);
    CHECK(reached.count(static_cast<ViewerAction>(a)) == 1);
  }
  CHECK(reached.count(ViewerAction::Orbit) == 0);
  CHECK(reached.count(ViewerAction::Pan) == 0);
  CHECK(reached.count(ViewerAction::Zoom) == 0);
}

TEST_CASE("viewer key map: input script key names give GLFW's key and button codes") {
  CHECK(view::script_key_code("a") == 65);
  CHECK(view::script_key_code("z") == 90);
  CHECK(view::script_key_code("0") == 48);
  CHECK(view::script_key_code("9") == 57);
  CHECK(view::script_key_code("up") == view::keys::kUp);
  CHECK(view::script_key_code("pagedown") == view::keys::kPageDown);
  CHECK(view::script_key_code("escape") == view::keys::kEscape);
  CHECK(view::script_key_code("plus") == view::keys::kKeypadAdd); // needs no Shift
  CHECK(view::script_key_code("minus") == view::keys::kMinus);
  CHECK(view::script_key_code("leftbracket") == view::keys::kLeftBracket);
  CHECK(view::script_key_code("rightbracket") == view::keys::kRightBracket);
  CHECK(view::script_key_code("space") == view::keys::kSpace);
  CHECK(view::script_key_code("tab") == view::keys::kTab);
  CHECK(!view::script_key_code("A")); // the script parser lower-cases names first
  CHECK(!view::script_key_code("shift+a"));
  CHECK(!view::script_key_code(""));
  CHECK(!view::script_key_code("f1"));
  // The script parser accepts exactly the names the key map knows.
  CHECK(view::is_script_key_name("rightbracket"));
  CHECK(!view::is_script_key_name("f1"));
  // A script's "key plus" is the key map's level up, "key rightbracket" its opacity up.
  CHECK(view::key_action(*view::script_key_code("plus"), 0) == ViewerAction::StillLevelUp);
  CHECK(view::key_action(*view::script_key_code("rightbracket"), 0) == ViewerAction::OpacityUp);
  CHECK(view::script_button_code(view::MouseButton::Left) == view::keys::kMouseLeft);
  CHECK(view::script_button_code(view::MouseButton::Right) == view::keys::kMouseRight);
  CHECK(view::script_button_code(view::MouseButton::Middle) == view::keys::kMouseMiddle);
}
