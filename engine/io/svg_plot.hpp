#pragma once
// A log-log scatter plot as SVG with real text (axes, decade ticks, labels, legend): what
// `amrvr bench accuracy` draws its error-against-time plot with. SVG rather than a raster: the
// text stays text (searchable, scalable, no font to draw by hand) and any browser shows it.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace amrvr::io {

struct PlotSeries {
  std::string name;                              // legend entry
  std::string color;                             // any SVG colour: "#2858c8", "red"
  std::vector<std::pair<double, double>> points; // (x, y), both > 0 to be drawn
  double radius = 4.0;                           // marker radius in px; 0: no markers
  bool ring = false;                             // markers as outlines (drawn over other series)
  bool line = false;                             // joins the points in x order
};

struct LogLogPlot {
  std::string title;
  std::string x_label;
  std::string y_label;
  // Values below this floor (zero errors among them) are drawn at it; > 0.
  double y_floor = 1e-300;
  std::vector<PlotSeries> series; // drawn in order, later ones on top
  int width = 800, height = 560;
};

// The plot as an SVG document. Axes span whole decades around every drawn point.
[[nodiscard]] std::string to_svg(const LogLogPlot& plot);
// Throws std::runtime_error (environment) when the file cannot be written.
void write_svg(const std::filesystem::path& path, const LogLogPlot& plot);

} // namespace amrvr::io
