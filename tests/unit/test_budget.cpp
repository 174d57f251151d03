// --budget-ms: the front of `bench accuracy` read back, the choice per budget, device and size, and
// `amrvr render --budget-ms` applying it end to end (CPU rows, so no GPU is needed).
#include "render/budget.hpp"
#include "support/temp_dir.hpp"

#include "core/error.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <string>

using namespace amrvr;

namespace {

const char* kHeader = "group,renderer,device,samples_per_cell,target,sampling,max_level,size,"
                      "volume_precision,segments,frame_ms,"
                      "gpu_ms,slices,rmse_vs_level,max_abs_vs_level,psnr_vs_level,rmse_vs_full,max_"
                      "abs_vs_full,psnr_vs_full,pareto\n";

std::string write(const test::TempDir& dir, const std::string& name, const std::string& text) {
  const auto path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

} // namespace

TEST_CASE("budget: the front's Pareto rows, the most accurate that fits, scaled by pixel count") {
  test::TempDir dir("amrvr-budget");
  const std::string csv = write(
      dir, "a.csv",
      std::string(kHeader) +
          "x,vulkan,\"llvmpipe (LLVM 15, 256 "
          "bits)\",0.5,rgba16f,nearest,0,512,float16,exact,100,0,0,0,0,0,0.02,0,0,1\n"
          "x,vulkan,\"llvmpipe (LLVM 15, 256 "
          "bits)\",1,rgba32f,linear,1,512,float32,exact,400,0,0,0,0,0,0.005,0,0,1\n"
          "x,vulkan,\"llvmpipe (LLVM 15, 256 "
          "bits)\",2,rgba32f,linear,2,512,float32,exact,300,0,0,0,0,0,0.001,0,0,0\n"
          "x,vulkan,\"Other GPU\",1,rgba16f,nearest,2,512,float32,exact,1,0,0,0,0,0,0.0001,0,0,1\n"
          "x,cpu,\"cpu\",0,-,nearest,2,512,float32,-,900,0,0,0,0,inf,0,0,inf,1\n");
  const auto front = render::read_accuracy_front(csv);
  REQUIRE(front.size() == 4);                               // the row not on the front is left out
  CHECK(front[0].device == "llvmpipe (LLVM 15, 256 bits)"); // quoted commas
  const std::string dev = "llvmpipe (LLVM 15, 256 bits)";

  auto c = render::choose_for_budget(front, dev, 512, 512, 500);
  REQUIRE(c);
  CHECK(c->fits);
  CHECK(c->point.rmse_vs_full == 0.005); // not the other device's 1 ms point, not the CPU's 900 ms
  c = render::choose_for_budget(front, dev, 512, 512, 1000);
  REQUIRE(c);
  CHECK(c->point.renderer == "cpu"); // exact, and it fits
  // At 1024² every time is four times longer: 400 ms becomes 1600 ms.
  c = render::choose_for_budget(front, dev, 1024, 1024, 500);
  REQUIRE(c);
  CHECK(c->point.rmse_vs_full == 0.02);
  CHECK(c->predicted_ms == doctest::Approx(400.0));
  // Nothing fits: the fastest, flagged.
  c = render::choose_for_budget(front, dev, 512, 512, 10);
  REQUIRE(c);
  CHECK_FALSE(c->fits);
  CHECK(c->point.frame_ms == 100);
  // A device never measured still has the CPU rows.
  c = render::choose_for_budget(front, "unknown", 512, 512, 10);
  REQUIRE(c);
  CHECK(c->point.renderer == "cpu");
  CHECK_FALSE(render::choose_for_budget({}, dev, 512, 512, 10));

  render::Scene scene;
  render::apply(front[1], scene);
  CHECK(scene.renderer.name == render::RendererKind::Vulkan);
  CHECK(scene.renderer.target == render::TargetFormat::Rgba32f);
  CHECK(scene.frame.samples_per_cell == 1.0);
  CHECK(scene.frame.sampling == render::Sampling::Linear);
  CHECK(scene.frame.max_level == 1);
  CHECK(scene.renderer.volume_precision == render::VolumePrecision::Float);
}

TEST_CASE("budget: a malformed front names the file, line and column") {
  test::TempDir dir("amrvr-budget-bad");
  const auto message = [](const std::string& path) {
    try {
      (void)render::read_accuracy_front(path);
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message((dir / "missing.csv").string()).find("cannot open") != std::string::npos);
  const std::string no_col = write(dir, "c.csv", "renderer,device\ncpu,cpu\n");
  CHECK(message(no_col).find("no column 'samples_per_cell'") != std::string::npos);
  const std::string bad_num =
      write(dir, "n.csv",
            std::string(kHeader) +
                "x,cpu,\"cpu\",0,-,nearest,2,512,float32,-,fast,0,0,0,0,inf,0,0,inf,1\n");
  const std::string m = message(bad_num);
  CHECK(m.find("line 2") != std::string::npos);
  CHECK(m.find("frame_ms") != std::string::npos);
}

TEST_CASE("amrvr render --budget-ms: applies the chosen setting") {
  test::TempDir dir("amrvr-budget-cli");
  const std::string csv =
      write(dir, "a.csv",
            std::string(kHeader) +
                "x,cpu,\"cpu\",0,-,nearest,0,64,float32,-,1,0,0,0,0,inf,0.01,0,inf,1\n"
                "x,cpu,\"cpu\",0,-,nearest,2,64,float32,-,1000,0,0,0,0,inf,0,0,inf,1\n");
  std::string out;
  const std::string cmd =
      std::string(AMRVR_BINARY) + " render preset:small --renderer cpu --size 64x64 --raw " +
      (dir / "b.npy").string() + " --accuracy-front " + csv + " --budget-ms 50 2>&1";
  REQUIRE(test::run_command(cmd, &out) == 0);
  CAPTURE(out);
  CHECK(out.find("budget 50 ms: cpu") != std::string::npos);
  CHECK(out.find("max level 0") !=
        std::string::npos); // the 1000 ms full-hierarchy point does not fit
  const std::string bad = std::string(AMRVR_BINARY) + " render preset:small --renderer cpu --raw " +
                          (dir / "c.npy").string() + " --accuracy-front " +
                          (dir / "none.csv").string() + " --budget-ms 50 2>&1";
  CHECK(test::run_command(bad, &out) != 0);
  CHECK(out.find("none.csv: cannot open") != std::string::npos);
}
