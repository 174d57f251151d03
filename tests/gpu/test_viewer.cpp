// `amrvr view` end to end under Xvfb (issue 5): the test starts its own X server on a free display
// (Xvfb -displayfd picks one), runs the viewer with the validation layer on (`--validation`: any
// validation message makes the viewer exit 1), and kills the server. Without Xvfb it says so and
// checks nothing.
//
// Oracles: the screenshot is read back from the presented swapchain image, so it went through the
// whole present path (host RGBA8 -> staging -> image -> blit -> swapchain); it must match
// `amrvr render --renderer vulkan` of the same view. Both use the same renderer and the same
// 8-bit conversion, and a same-size blit is an exact copy, so the stated tolerance is tight: every
// channel within 1/255 (in practice the bytes are identical).
//
// Streamed loading is made deterministic with the hidden `--load-delay-ms` (a slow disk): the
// oracle for "closing mid-load exits cleanly" is the loader's own report (it stopped, levels left
// unloaded) and the frame-time CSV (no frame used a level that was not loaded yet).
#include "io/image.hpp"
#include "render/renderer_settings.hpp"
#include "render/scene.hpp"
#include "support/renderer_settings_given.hpp"
#include "support/temp_dir.hpp"
#include "support/xvfb.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

// Aliases, not `using namespace amrvr`: in a unity batch a later file's Vulkan headers would find
// amrvr::vk beside ::vk through the directive (this file includes no Vulkan header of its own).
namespace io = amrvr::io;
namespace render = amrvr::render;
namespace test = amrvr::test;
using amrvr::test::have_xvfb;
using amrvr::test::Xvfb;

namespace {

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

// Max and mean absolute channel difference (RGB), in 8-bit steps.
std::pair<int, double> difference(const io::Rgba8Image& a, const io::Rgba8Image& b) {
  int max = 0;
  double sum = 0;
  for (std::size_t k = 0; k < a.rgba.size(); ++k) {
    if (k % 4 == 3) continue;
    const int d = std::abs(int(a.rgba[k]) - int(b.rgba[k]));
    max = std::max(max, d);
    sum += d;
  }
  return {max, sum / (a.rgba.size() * 3.0 / 4.0)};
}

int lit_pixels(const io::Rgba8Image& a) {
  int n = 0;
  for (std::size_t k = 0; k < a.rgba.size(); k += 4)
    n += (a.rgba[k] | a.rgba[k + 1] | a.rgba[k + 2]) != 0;
  return n;
}

// The viewer's environment: the test's display, lavapipe with two threads.
std::string view_command(const Xvfb& x, const std::string& args) {
  // A bounded run: a viewer that never ends fails the test instead of hanging it.
  return "DISPLAY=" + x.display() + " LP_NUM_THREADS=2 timeout 120 " + std::string(AMRVR_BINARY) +
         " view preset:small --validation --no-key-list " + args;
}

} // namespace

TEST_CASE(
    "viewer: a scripted camera path with a resize, screenshot equals `render` of the same view") {
  REQUIRE_MESSAGE(have_xvfb(),
                  "Xvfb is not installed: amrvr.sh installs it (apt-get install xvfb)");
  Xvfb x;
  test::TempDir dir("amrvr-viewer");
  // Four frames of an orbit; the window grows from 128x96 to 160x120 before frame 2.
  write_file(dir / "path.json", R"({"format_version": 1, "keyframes": [
      {"frame": 0, "eye": [2.5, -1.5, 1.8], "center": [0.5, 0.5, 0.5]},
      {"frame": 3, "eye": [2.2, 2.0, 1.5], "center": [0.5, 0.5, 0.5]}]})");
  write_file(dir / "input.txt", "2 resize 160 120\n");
  std::string out;
  const int rc = test::run_command(
      view_command(x, "--size 128x96 --camera-path " + (dir / "path.json").string() +
                          " --input-script " + (dir / "input.txt").string() + " --screenshot " +
                          (dir / "shot.png").string() + " --frame-times " +
                          (dir / "times.csv").string()),
      &out);
  INFO(out);
  REQUIRE(rc == 0);
  CHECK(out.find("validation") == std::string::npos);
  CHECK(out.find("swapchain builds") != std::string::npos);
  CHECK(out.find("1 swapchain builds") == std::string::npos); // rebuilt for the resize

  const io::Rgba8Image shot = io::read_png(dir / "shot.png");
  CHECK(shot.width == 160);
  CHECK(shot.height == 120);

  // Frame times: the moving frames are at half resolution with the transient level, the last one
  // is the full-quality still frame.
  std::ifstream times(dir / "times.csv");
  std::string line, last;
  int moving = 0;
  std::getline(times, line);
  while (std::getline(times, line)) {
    if (line.find(",moving,") != std::string::npos) ++moving;
    last = line;
  }
  CHECK(moving >= 3);
  CHECK(last.find(",full,2,1.000,160,120,") != std::string::npos);
  CHECK(out.find("loading: all 3 levels loaded (51 grids") !=
        std::string::npos); // streamed in full

  REQUIRE(test::run_command(
              std::string(AMRVR_BINARY) +
                  " render preset:small --renderer vulkan --size 160x120 --eye 2.2,2.0,1.5 "
                  "--center 0.5,0.5,0.5 --quiet --out " +
                  (dir / "ref.png").string(),
              &out) == 0);
  const io::Rgba8Image ref = io::read_png(dir / "ref.png");
  REQUIRE(ref.width == shot.width);
  REQUIRE(ref.height == shot.height);
  CHECK(lit_pixels(ref) > 160 * 120 / 10); // the data set is on screen
  const auto [max, mean] = difference(shot, ref);
  CHECK(max <= 1);
  CHECK(mean <= 0.05);
}

TEST_CASE("viewer: synthetic mouse and key input changes the view, `C` prints a scene `render` "
          "reproduces") {
  REQUIRE_MESSAGE(have_xvfb(),
                  "Xvfb is not installed: amrvr.sh installs it (apt-get install xvfb)");
  Xvfb x;
  test::TempDir dir("amrvr-viewer-input");
  // Frame 1: orbit by dragging 30 px right (pi/96 per pixel of the 96 px window height: 56.25
  // degrees about +z) and 20 px down, wheel three steps closer; frame 2: print the scene.
  write_file(dir / "input.txt", "1 drag left 20 40 50 60\n"
                                "1 scroll 3\n"
                                "2 key c\n");
  std::string still_out, out;
  REQUIRE(test::run_command(view_command(x, "--size 128x96 --frames 2 --screenshot " +
                                                (dir / "still.png").string()),
                            &still_out) == 0);
  const int rc = test::run_command(
      view_command(x, "--size 128x96 --frames 3 --input-script " + (dir / "input.txt").string() +
                          " --screenshot " + (dir / "moved.png").string()),
      &out);
  INFO(out);
  REQUIRE(rc == 0);
  CHECK(out.find("validation") == std::string::npos);
  const io::Rgba8Image still = io::read_png(dir / "still.png");
  const io::Rgba8Image moved = io::read_png(dir / "moved.png");
  REQUIRE(still.width == moved.width);
  // The view changed: a good share of the pixels differ clearly (the image is mostly dark
  // background, so a mean would say little).
  int changed = 0;
  for (std::size_t k = 0; k < still.rgba.size(); k += 4) {
    int d = 0;
    for (std::size_t c = 0; c < 3; ++c)
      d = std::max(d, std::abs(int(still.rgba[k + c]) - int(moved.rgba[k + c])));
    changed += d > 4 ? 1 : 0;
  }
  MESSAGE("pixels changed by the input: " << changed << " of " << still.width * still.height);
  CHECK(changed > still.width * still.height / 20);

  // The printed scene: from the first line that is "{" to the matching "}" line.
  const std::string text = "\n" + out;
  const auto begin = text.find("\n{\n");
  REQUIRE(begin != std::string::npos);
  const auto end = text.find("\n}\n", begin);
  REQUIRE(end != std::string::npos);
  const std::string scene = text.substr(begin + 1, end - begin + 2);
  const auto j = nlohmann::json::parse(scene);
  const auto eye = j.at("camera").at("eye");
  const auto center = j.at("camera").at("center");
  // Home: the default view from direction (1, 0.8, 0.6); dragging right turns the viewer by
  // -30·pi/96 about +z (clockwise seen from above); the vertical drag leaves the azimuth alone.
  const double ex = eye[0].get<double>() - center[0].get<double>();
  const double ey = eye[1].get<double>() - center[1].get<double>();
  const double a = -30.0 * 3.14159265358979323846 / 96.0;
  const double hx = std::cos(a) - 0.8 * std::sin(a), hy = std::sin(a) + 0.8 * std::cos(a);
  CHECK((ex * hx + ey * hy) / std::hypot(ex, ey) / std::hypot(hx, hy) ==
        doctest::Approx(1.0).epsilon(1e-6));
  write_file(dir / "scene.json", scene);
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " render --scene " +
                                (dir / "scene.json").string() + " --quiet --out " +
                                (dir / "ref.png").string(),
                            &out) == 0);
  const io::Rgba8Image ref = io::read_png(dir / "ref.png");
  REQUIRE(ref.width == moved.width);
  REQUIRE(ref.height == moved.height);
  const auto [max, mean] = difference(moved, ref);
  CHECK(max <= 1);
  CHECK(mean <= 0.05);
}

TEST_CASE("viewer: each renderer and frame setting given to `view` reaches the scene its frame "
          "source gets (--print-scene, no window)") {
  // --print-scene prints what `C` prints, the scene every still frame hands the frame source and
  // whose renderer settings the local source is made with, then ends before a window or device.
  test::TempDir dir("amrvr-viewer-settings");
  const auto scene_of_view = [&](const std::string& args) {
    std::string out;
    const int rc = test::run_command(
        std::string(AMRVR_BINARY) + " view preset:small --print-scene --no-key-list " + args, &out);
    INFO(out);
    REQUIRE(rc == 0);
    write_file(dir / "s.json", out);
    return render::read_scene(dir / "s.json");
  };
  const render::Scene s = scene_of_view(
      std::string(test::kRendererSettingsGiven) +
      " --device llvmpipe --size 40x30 --mode emission --sampling linear --lod 2 "
      "--samples-per-cell 0.5 --max-level 1 --reference-length 0.05 --background 0.1,0.2,0.3 "
      "--tf magma --tf-opacity 0.4");
  test::check_renderer_settings_given(s.renderer);
  CHECK(s.renderer.device == "llvmpipe");
  // The frame's settings, each away from its default too.
  const render::FrameDescription& f = s.frame;
  const render::FrameDescription df;
  CHECK(f.width == 40);
  CHECK(f.height == 30);
  CHECK(f.mode == render::RenderMode::Emission);
  CHECK(f.sampling == render::Sampling::Linear);
  CHECK(f.lod_pixels == 2.0);
  CHECK(f.samples_per_cell == 0.5);
  CHECK(f.max_level == 1);
  CHECK(f.reference_length == 0.05);
  CHECK(f.background == render::Vec3{0.1, 0.2, 0.3});
  CHECK(f.mode != df.mode);
  CHECK(f.sampling != df.sampling);
  REQUIRE(s.tf);
  CHECK(s.tf->preset == "magma");
  CHECK(s.tf->opacity == doctest::Approx(0.4));
  // The default renderer of a Vulkan build is the slicer.
  CHECK(scene_of_view("").renderer.name == render::RendererKind::Vulkan);
}

namespace {

struct TimeRow {
  std::string stage;
  int level = 0, loaded = 0, width = 0, height = 0;
  double scale = 0;
};

// frame,t_s,seconds,stage,level,scale,width,height,patches,loaded_level
std::vector<TimeRow> read_times(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  REQUIRE(line == "frame,t_s,seconds,stage,level,scale,width,height,patches,loaded_level");
  std::vector<TimeRow> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> f;
    for (std::string c; std::getline(ss, c, ',');)
      f.push_back(c);
    REQUIRE(f.size() == 10);
    rows.push_back({f[3], std::stoi(f[4]), std::stoi(f[9]), std::stoi(f[6]), std::stoi(f[7]),
                    std::stod(f[5])});
  }
  return rows;
}

} // namespace

TEST_CASE("viewer: streamed loading shows coarse levels first, escape mid-load stops the loader "
          "and exits 0") {
  REQUIRE_MESSAGE(have_xvfb(),
                  "Xvfb is not installed: amrvr.sh installs it (apt-get install xvfb)");
  Xvfb x;
  test::TempDir dir("amrvr-viewer-load");
  // 300 ms before each of preset:small's 51 grids (8 + 8 + 35): level 0 after 2.4 s, everything
  // after 15.3 s. Escape comes at frame 3, once frames are drawn from level 0.
  write_file(dir / "input.txt", "1 drag left 20 40 50 60\n3 key escape\n");
  std::string out;
  const int rc = test::run_command(
      view_command(x, "--size 96x64 --load-delay-ms 300 --frames 6 --input-script " +
                          (dir / "input.txt").string() + " --frame-times " +
                          (dir / "times.csv").string()),
      &out);
  INFO(out);
  REQUIRE(rc == 0);
  CHECK(out.find("validation") == std::string::npos);
  CHECK(out.find("loading: level 0 of 0..2 ready (8 of 51 grids") != std::string::npos);
  CHECK(out.find("loading: stopped at loading level 2/3") != std::string::npos);
  CHECK(out.find("all 3 levels loaded") == std::string::npos);
  const auto rows = read_times(dir / "times.csv");
  REQUIRE(!rows.empty());
  for (const TimeRow& r : rows) {
    CHECK(r.level <= r.loaded); // never a level that is still streaming
    CHECK(r.loaded < 2);
    CHECK(r.stage != "full");
  }
}

TEST_CASE("viewer: --budget-ms picks the moving setting from the front, a missing front is named") {
  REQUIRE_MESSAGE(have_xvfb(),
                  "Xvfb is not installed: amrvr.sh installs it (apt-get install xvfb)");
  test::TempDir dir("amrvr-viewer-budget");
  std::string out;
  const std::string missing = (dir / "no-such-front.csv").string();
  {
    Xvfb x;
    CHECK(test::run_command(
              view_command(x, "--frames 1 --budget-ms 50 --accuracy-front " + missing), &out) != 0);
    CHECK(out.find(missing) != std::string::npos);
  }
  // CPU-renderer rows measured at 64x64 (4096 px). The 128x96 window at the default moving scale
  // 0.5 is 64x48 = 3072 px: level 1 takes 40 * 3072/4096 = 30 ms and fits 50 ms, level 2 (750 ms)
  // does not; at the next scale up (91x68 px) level 1 would take 60 ms. So moving frames are level
  // 1 at 50 % (without the budget they would be level 0, two below the still level); the still
  // frame stays level 2 at full size.
  write_file(dir / "front.csv", "group,renderer,device,samples_per_cell,target,sampling,max_level,"
                                "size,volume_precision,segments,frame_ms,"
                                "gpu_ms,slices,rmse_vs_level,max_abs_vs_level,psnr_vs_level,rmse_"
                                "vs_full,max_abs_vs_full,psnr_vs_full,pareto\n"
                                "x,cpu,cpu,0,-,nearest,0,64,float32,-,1,0,0,0,0,0,0.1,0,0,1\n"
                                "x,cpu,cpu,0,-,nearest,1,64,float32,-,40,0,0,0,0,0,0.01,0,0,1\n"
                                "x,cpu,cpu,0,-,nearest,2,64,float32,-,1000,0,0,0,0,0,0,0,0,1\n");
  write_file(dir / "path.json", R"({"format_version": 1, "keyframes": [
      {"frame": 0, "eye": [2.5, -1.5, 1.8], "center": [0.5, 0.5, 0.5]},
      {"frame": 2, "eye": [2.2, 2.0, 1.5], "center": [0.5, 0.5, 0.5]}]})");
  Xvfb x;
  const int rc = test::run_command(
      view_command(x, "--renderer cpu --size 128x96 --budget-ms 50 --accuracy-front " +
                          (dir / "front.csv").string() + " --camera-path " +
                          (dir / "path.json").string() + " --frame-times " +
                          (dir / "times.csv").string()),
      &out);
  INFO(out);
  REQUIRE(rc == 0);
  CHECK(out.find("budget 50 ms while moving: level 1, 50 % resolution") != std::string::npos);
  const auto rows = read_times(dir / "times.csv");
  int moving = 0;
  for (const TimeRow& r : rows)
    if (r.stage == "moving") {
      ++moving;
      CHECK(r.level == 1);
      CHECK(r.width == 64);
      CHECK(r.height == 48);
    }
  CHECK(moving >= 2);
  REQUIRE(!rows.empty());
  CHECK(rows.back().stage == "full");
  CHECK(rows.back().level == 2);
  CHECK(rows.back().width == 128);
}
