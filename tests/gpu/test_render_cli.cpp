// `amrvr render` end to end with the Vulkan slicer as the default renderer: every example scene
// in docs/scenes against the CPU renderer's slice-equivalent mode (the independent oracle), scene
// files reproducing a command line exactly, and clear errors for bad scenes and missing devices.
// The binary runs with the validation layer on (AMRVR_VALIDATION=1): any message it prints fails.
#include "io/image.hpp"
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

// Aliases rather than `using namespace amrvr`: in a unity batch that would make ::vk ambiguous for
// the Vulkan headers of the files after this one.
namespace io = amrvr::io;
namespace test = amrvr::test;

namespace {

int run_amrvr(const std::string& args, std::string* out = nullptr,
              const std::string& env = "AMRVR_VALIDATION=1") {
  return test::run_command(env + " " + std::string(AMRVR_BINARY) + " " + args + " 2>&1", out);
}

void check_no_validation(const std::string& out) {
  CHECK(out.find("validation error") == std::string::npos);
  CHECK(out.find("validation warning") == std::string::npos);
}

std::vector<std::filesystem::path> example_scenes() {
  std::vector<std::filesystem::path> files;
  for (const auto& e :
       std::filesystem::directory_iterator(std::filesystem::path(AMRVR_SOURCE_DIR) / "docs/scenes"))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

} // namespace

TEST_CASE(
    "amrvr render: every docs/scenes example with the Vulkan default matches the CPU slice mode") {
  test::TempDir dir("amrvr-render-scenes");
  const auto scenes = example_scenes();
  REQUIRE(scenes.size() >= 4);
  for (const auto& scene : scenes) {
    CAPTURE(scene);
    const std::string vk_npy = (dir / "vk.npy").string(), cpu_npy = (dir / "cpu.npy").string();
    std::string out;
    REQUIRE(run_amrvr("render --scene " + scene.string() + " --size 64x64 --stats --raw " + vk_npy,
                      &out) == 0);
    CAPTURE(out);
    // The default renderer and target; rgba32f only where the float16 remedy chose it (a dvr
    // frame predicted to stagnate, any emission frame), as --stats says.
    const bool remedied = out.find("was drawn into rgba32f") != std::string::npos;
    CHECK(out.find(remedied ? "/vulkan rgba32f on " : "/vulkan rgba16f on ") != std::string::npos);
    CHECK(out.find("stats: slices ") != std::string::npos);
    check_no_validation(out);
    REQUIRE(run_amrvr("render --scene " + scene.string() +
                          " --size 64x64 --renderer cpu --cpu-integration slice --raw " + cpu_npy,
                      &out) == 0);
    const auto a = io::read_npy(vk_npy), b = io::read_npy(cpu_npy);
    REQUIRE(a.shape == std::vector<std::size_t>{64, 64, 4});
    REQUIRE(b.shape == a.shape);
    double max_abs = 0.0, sum_sq = 0.0, signal = 0.0;
    for (std::size_t i = 0; i < a.data.size(); ++i) {
      const double d = std::abs(static_cast<double>(a.data[i]) - static_cast<double>(b.data[i]));
      max_abs = std::max(max_abs, d);
      sum_sq += d * d;
      signal = std::max(signal, std::abs(static_cast<double>(b.data[i])));
    }
    const double rmse = std::sqrt(sum_sq / static_cast<double>(a.data.size()));
    MESSAGE(scene.filename().string()
            << ": max abs " << max_abs << ", RMSE " << rmse << ", max value " << signal);
    CHECK(signal > 0.05); // an image to compare, not two empty ones
    // rgba16f blending rounds to 11 bits (4.9e-4 relative) at every one of the ~100-300 slices a
    // ray crosses in bubble, so the error grows with the value accumulated; emission (values up
    // to 2.2 here) is drawn into rgba32f by the remedy, and its bound scales with its peak.
    const double scale = std::max(1.0, signal);
    CHECK(max_abs <= 3e-2 * scale);
    CHECK(rmse <= 8e-3 * scale);
  }
}

TEST_CASE("amrvr render: --save-scene then --scene reproduces the image exactly") {
  test::TempDir dir("amrvr-render-save-scene");
  struct Case {
    std::string args;
  };
  const std::vector<Case> cases = {
      {"preset:small --size 48x40 --eye 2,1.5,1.8 --center 0.5,0.5,0.5 --fov 35 --tf magma "
       "--tf-opacity 0.5"},
      {"preset:small --size 40x48 --ortho --dir 0.2,-1,0.3 --mode emission --tf inferno --tf-range "
       "1,2.5 "
       "--sampling linear --target rgba32f"},
      {"preset:small --size 32x32 --renderer cpu --cpu-integration slice --mode mip "
       "--samples-per-cell 2"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.args);
    const auto scene = dir / "s.json", a = dir / "a.npy", b = dir / "b.npy";
    std::string out;
    REQUIRE(run_amrvr("render " + c.args + " --quiet --raw " + a.string() + " --save-scene " +
                          scene.string(),
                      &out) == 0);
    CAPTURE(out);
    check_no_validation(out);
    REQUIRE(std::filesystem::exists(scene));
    REQUIRE(run_amrvr("render --scene " + scene.string() + " --quiet --raw " + b.string(), &out) ==
            0);
    check_no_validation(out);
    const std::string ba = test::file_bytes(a), bb = test::file_bytes(b);
    CHECK(ba.size() > 1000);
    CHECK(ba == bb);
    // A command-line option overrides the scene file, the rest stays.
    REQUIRE(
        run_amrvr("render --scene " + scene.string() + " --size 16x8 --quiet --raw " + b.string(),
                  &out) == 0);
    CHECK(io::read_npy(b).shape == std::vector<std::size_t>{8, 16, 4});
  }
}

TEST_CASE("amrvr render: a bad scene file and a missing Vulkan device are clear errors") {
  test::TempDir dir("amrvr-render-bad-scene");
  const auto scene = dir / "bad.json";
  std::ofstream(scene)
      << R"({"dataset": "preset:small", "camera": {"projection": "perspective", "eye": [1, 2]}})";
  std::string out;
  CHECK(run_amrvr("render --scene " + scene.string() + " --out " + (dir / "x.png").string(),
                  &out) == 1);
  CHECK(out.find("error: " + scene.string() + ": camera.eye: expected 3 numbers") !=
        std::string::npos);
  std::ofstream(scene) << R"({"dataset": "preset:small", "renderer": {"nmae": "cpu"}})";
  CHECK(run_amrvr("render --scene " + scene.string() + " --out " + (dir / "x.png").string(),
                  &out) == 1);
  CHECK(out.find("renderer.nmae: unknown key") != std::string::npos);

  // No Vulkan driver (the loader is pointed at none): the default falls back to the CPU renderer
  // with one warning line; an explicit --renderer vulkan is an error.
  const std::string no_driver =
      "VK_ICD_FILENAMES=/nonexistent/icd.json VK_DRIVER_FILES=/nonexistent/icd.json";
  const std::string npy = (dir / "f.npy").string();
  REQUIRE(run_amrvr("render preset:small --size 16x16 --raw " + npy, &out, no_driver) == 0);
  CAPTURE(out);
  CHECK(out.find("warning: no Vulkan device") != std::string::npos);
  CHECK(out.find("rendering with the CPU renderer") != std::string::npos);
  CHECK(out.find("/cpu exact") != std::string::npos);
  CHECK(run_amrvr("render preset:small --size 16x16 --renderer vulkan --raw " + npy, &out,
                  no_driver) == 1);
  CHECK(out.find("error: no Vulkan device") != std::string::npos);
  CHECK(out.find("warning") == std::string::npos);
  // A device that does not exist is an error too, never a silent fallback.
  CHECK(run_amrvr("render preset:small --size 16x16 --device no-such-gpu --raw " + npy, &out) == 1);
  CHECK(out.find("error: ") != std::string::npos);
  CHECK(out.find("no-such-gpu") != std::string::npos);
}

TEST_CASE("amrvr render: --gpu-timeout ends a long frame with a clear error, validation clean") {
  test::TempDir dir("amrvr-render-timeout");
  std::string out;
  // 1 µs: every frame is longer. Exit status 1, the error, no crash, no validation message.
  CHECK(run_amrvr("render preset:small --size 256x256 --gpu-timeout 0.000001 --out " +
                      (dir / "t.png").string(),
                  &out) == 1);
  CAPTURE(out);
  CHECK(out.find("error: ") != std::string::npos);
  CHECK(out.find("the GPU did not finish within the GPU timeout of 1e-06 s") != std::string::npos);
  check_no_validation(out);
  CHECK_FALSE(std::filesystem::exists(dir / "t.png"));
  CHECK(run_amrvr("render preset:small --size 16x16 --gpu-timeout -1 --out " +
                      (dir / "t.png").string(),
                  &out) == 1);
  CHECK(out.find("error: --gpu-timeout: expected a number of seconds >= 0") != std::string::npos);
}
