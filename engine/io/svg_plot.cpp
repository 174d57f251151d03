#include "io/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace amrvr::io {
namespace {

std::string escape(const std::string& s) {
  std::string r;
  for (const char c : s) {
    switch (c) {
    case '&':
      r += "&amp;";
      break;
    case '<':
      r += "&lt;";
      break;
    case '>':
      r += "&gt;";
      break;
    case '"':
      r += "&quot;";
      break;
    default:
      r += c;
    }
  }
  return r;
}

// Pixel coordinates with two decimals: enough for any screen, short enough to read the file.
std::string px(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

// 10^k as "1", "10", "100" for small k, else "10" with a superscript exponent.
std::string decade_label(int k) {
  if (k >= 0 && k <= 3) return std::to_string(static_cast<int>(std::lround(std::pow(10.0, k))));
  return "10<tspan dy=\"-6\" font-size=\"10\">" + std::to_string(k) + "</tspan>";
}

struct Range {
  int lo = 0, hi = 1; // whole decades
};

Range decades(double vmin, double vmax) {
  Range r{static_cast<int>(std::floor(std::log10(vmin))),
          static_cast<int>(std::ceil(std::log10(vmax)))};
  if (r.hi <= r.lo) r.hi = r.lo + 1;
  return r;
}

void line(std::ostream& o, double x1, double y1, double x2, double y2, const std::string& stroke,
          double width = 1.0) {
  o << "<line x1=\"" << px(x1) << "\" y1=\"" << px(y1) << "\" x2=\"" << px(x2) << "\" y2=\""
    << px(y2) << "\" stroke=\"" << escape(stroke) << "\" stroke-width=\"" << px(width) << "\"/>\n";
}

void marker(std::ostream& o, double x, double y, const PlotSeries& s) {
  o << "<circle cx=\"" << px(x) << "\" cy=\"" << px(y) << "\" r=\"" << px(s.radius) << "\" "
    << (s.ring ? "fill=\"none\" stroke-width=\"2\" stroke=\"" : "fill=\"") << escape(s.color)
    << "\"/>\n";
}

// `attrs` are written as given (they hold no user text); `body` is escaped unless `markup`.
void text(std::ostream& o, double x, double y, const std::string& attrs, const std::string& body,
          bool markup = false) {
  o << "<text x=\"" << px(x) << "\" y=\"" << px(y) << "\" " << attrs << '>'
    << (markup ? body : escape(body)) << "</text>\n";
}

} // namespace

std::string to_svg(const LogLogPlot& plot) {
  const double W = plot.width, H = plot.height, L = 90, R = 30, T = 40, B = 60;
  const auto y_of = [&](double y) { return std::max(y, plot.y_floor); };
  double xmin = std::numeric_limits<double>::infinity(), xmax = 0.0;
  double ymin = std::numeric_limits<double>::infinity(), ymax = 0.0;
  for (const auto& s : plot.series)
    for (const auto& [x, y] : s.points) {
      if (!(x > 0.0) || !(y_of(y) > 0.0) || !std::isfinite(x) || !std::isfinite(y_of(y))) continue;
      xmin = std::min(xmin, x);
      xmax = std::max(xmax, x);
      ymin = std::min(ymin, y_of(y));
      ymax = std::max(ymax, y_of(y));
    }
  if (!(xmax > 0.0))
    xmin = 1.0, xmax = 10.0, ymin = 1.0, ymax = 10.0; // nothing to draw: empty axes
  const Range xr = decades(xmin, xmax), yr = decades(ymin, ymax);
  const auto X = [&](double x) {
    return L + (std::log10(x) - xr.lo) / (xr.hi - xr.lo) * (W - L - R);
  };
  const auto Y = [&](double y) {
    return H - B - (std::log10(y_of(y)) - yr.lo) / (yr.hi - yr.lo) * (H - T - B);
  };
  const auto drawn = [&](const std::pair<double, double>& p) {
    return p.first > 0.0 && std::isfinite(p.first) && std::isfinite(y_of(p.second)) &&
           y_of(p.second) > 0.0;
  };

  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << plot.width << "\" height=\""
    << plot.height << "\" viewBox=\"0 0 " << plot.width << ' ' << plot.height
    << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" font-size=\"13\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  text(o, W / 2, 24, "class=\"title\" text-anchor=\"middle\" font-size=\"15\"", plot.title);
  // Grid, ticks and tick labels at whole decades.
  o << "<g class=\"x-axis\">\n";
  for (int k = xr.lo; k <= xr.hi; ++k) {
    const double x = X(std::pow(10.0, k));
    line(o, x, T, x, H - B, "#ddd");
    line(o, x, H - B, x, H - B + 6, "black");
    text(o, x, H - B + 22, "class=\"tick\" text-anchor=\"middle\"", decade_label(k), true);
  }
  text(o, L + (W - L - R) / 2, H - 14, "class=\"label\" text-anchor=\"middle\"", plot.x_label);
  o << "</g>\n<g class=\"y-axis\">\n";
  for (int k = yr.lo; k <= yr.hi; ++k) {
    const double y = Y(std::pow(10.0, k));
    line(o, L, y, W - R, y, "#ddd");
    line(o, L - 6, y, L, y, "black");
    text(o, L - 10, y + 4, "class=\"tick\" text-anchor=\"end\"", decade_label(k), true);
  }
  // Rotated about its own anchor, so x and y are 0 and the transform places it.
  o << "<text class=\"label\" transform=\"translate(20 " << px(T + (H - T - B) / 2)
    << ") rotate(-90)\" text-anchor=\"middle\">" << escape(plot.y_label) << "</text>\n</g>\n";
  o << "<rect x=\"" << px(L) << "\" y=\"" << px(T) << "\" width=\"" << px(W - L - R)
    << "\" height=\"" << px(H - T - B) << "\" fill=\"none\" stroke=\"black\"/>\n";
  // The series.
  for (const auto& s : plot.series) {
    o << "<g class=\"series\" data-name=\"" << escape(s.name) << "\">\n";
    auto pts = s.points;
    std::erase_if(pts, [&](const auto& p) { return !drawn(p); });
    if (s.line && pts.size() >= 2) {
      std::sort(pts.begin(), pts.end());
      o << "<polyline fill=\"none\" stroke=\"" << escape(s.color)
        << "\" stroke-width=\"1.5\" points=\"";
      for (const auto& p : pts)
        o << px(X(p.first)) << ',' << px(Y(p.second)) << ' ';
      o << "\"/>\n";
    }
    if (s.radius > 0.0)
      for (const auto& p : pts)
        marker(o, X(p.first), Y(p.second), s);
    o << "</g>\n";
  }
  // Legend, top right inside the axes.
  o << "<g class=\"legend\">\n";
  const double lx = W - R - 170;
  double ly = T + 18;
  for (const auto& s : plot.series) {
    if (s.line) line(o, lx - 10, ly - 4, lx + 10, ly - 4, s.color, 1.5);
    if (s.radius > 0.0) marker(o, lx, ly - 4, s);
    text(o, lx + 18, ly, "", s.name);
    ly += 20;
  }
  o << "</g>\n</svg>\n";
  return o.str();
}

void write_svg(const std::filesystem::path& path, const LogLogPlot& plot) {
  std::ofstream f(path, std::ios::binary);
  f << to_svg(plot);
  if (!f) throw std::runtime_error(path.string() + ": cannot write");
}

} // namespace amrvr::io
