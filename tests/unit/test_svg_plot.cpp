// The SVG plot `bench accuracy` writes: a well-formed document (python3's XML parser reads it)
// whose text carries the title, the axis labels, the decade ticks and the legend.
#include "support/temp_dir.hpp"

#include "io/svg_plot.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <string>

using namespace amrvr;

namespace {

io::LogLogPlot sample_plot() {
  io::LogLogPlot p;
  p.title = "error against time <bubble & co>";
  p.x_label = "frame time (ms)";
  p.y_label = "RMSE vs exact";
  p.y_floor = 1e-7;
  p.series.push_back({.name = "vulkan",
                      .color = "#2858c8",
                      .points = {{12.0, 3e-3}, {150.0, 2e-4}, {900.0, 0.0}}});
  p.series.push_back({.name = "cpu", .color = "#149638", .points = {{4000.0, 1e-6}}});
  p.series.push_back({.name = "Pareto front",
                      .color = "#dc1e1e",
                      .points = {{12.0, 3e-3}, {900.0, 0.0}},
                      .radius = 6.0,
                      .ring = true,
                      .line = true});
  return p;
}

} // namespace

TEST_CASE("SVG plot: text elements for title, axis labels, decade ticks and legend, escaped") {
  const std::string svg = io::to_svg(sample_plot());
  CHECK(svg.rfind("<?xml", 0) == 0);
  CHECK(svg.find("<svg xmlns=\"http://www.w3.org/2000/svg\"") != std::string::npos);
  CHECK(svg.find(">frame time (ms)</text>") != std::string::npos);
  CHECK(svg.find(">RMSE vs exact</text>") != std::string::npos);
  CHECK(svg.find("error against time &lt;bubble &amp; co&gt;") != std::string::npos);
  for (const char* name : {">vulkan</text>", ">cpu</text>", ">Pareto front</text>"})
    CHECK(svg.find(name) != std::string::npos);
  // x spans 10 .. 10^4 ms, y 10^-7 (the zero error, at the floor) .. 10^-2.
  CHECK(svg.find(">10</text>") != std::string::npos);
  CHECK(svg.find("10<tspan dy=\"-6\" font-size=\"10\">4</tspan>") != std::string::npos);
  CHECK(svg.find("10<tspan dy=\"-6\" font-size=\"10\">-7</tspan>") != std::string::npos);
  CHECK(svg.find("10<tspan dy=\"-6\" font-size=\"10\">-2</tspan>") != std::string::npos);
  CHECK(svg.find("<polyline") != std::string::npos);
  CHECK(svg.find("nan") == std::string::npos);
  CHECK(svg.find("inf") == std::string::npos);
}

TEST_CASE("SVG plot: python3's XML parser reads the file and finds the labels") {
  test::TempDir dir("amrvr-svg");
  const auto path = dir / "plot.svg";
  io::write_svg(path, sample_plot());
  REQUIRE(std::filesystem::exists("/usr/bin/python3"));
  std::string out;
  const std::string cmd = "/usr/bin/python3 -c \"import sys, xml.etree.ElementTree as E; r = "
                          "E.parse(sys.argv[1]).getroot(); "
                          "ns = '{http://www.w3.org/2000/svg}'; assert r.tag == ns + 'svg', r.tag; "
                          "t = [''.join(e.itertext()) for e in r.iter(ns + 'text')]; "
                          "print(len(list(r.iter(ns + 'circle')))); "
                          "print('|'.join(t))\" " +
                          path.string();
  REQUIRE(test::run_command(cmd, &out) == 0);
  INFO(out);
  CHECK(out.rfind("9\n", 0) ==
        0); // 3 + 1 + 2 markers (the zero error at the floor), 3 in the legend
  CHECK(out.find("|frame time (ms)|") != std::string::npos);
  CHECK(out.find("|RMSE vs exact|") != std::string::npos);
  CHECK(out.find("|Pareto front") != std::string::npos);
}

TEST_CASE("SVG plot: nothing to draw gives empty axes, not NaN coordinates") {
  io::LogLogPlot p;
  p.x_label = "x";
  p.y_label = "y";
  p.series.push_back({.name = "none", .color = "black", .points = {{0.0, 1.0}, {-1.0, 2.0}}});
  const std::string svg = io::to_svg(p);
  CHECK(svg.find("nan") == std::string::npos);
  CHECK(svg.find("<circle cx") != std::string::npos); // the legend's marker only
  CHECK(svg.find(">none</text>") != std::string::npos);
}
