#include "render/budget.hpp"

#include "core/error.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <map>

namespace amrvr::render {

namespace {

// One CSV line: comma-separated, double quotes around fields that hold commas (no escapes).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (const char c : line) {
    if (c == '"')
      quoted = !quoted;
    else if (c == ',' && !quoted)
      out.emplace_back();
    else if (c != '\r')
      out.back() += c;
  }
  return out;
}

} // namespace

std::vector<FrontPoint> read_accuracy_front(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  if (!in)
    throw DataError(csv.string() +
                    ": cannot open (run `amrvr bench accuracy` to measure the front)");
  std::string line;
  if (!std::getline(in, line)) throw DataError(csv.string() + ": empty, expected a header line");
  const auto header = split_csv(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i)
    col[header[i]] = i;
  for (const char* name :
       {"renderer", "device", "samples_per_cell", "target", "sampling", "max_level", "size",
        "volume_precision", "frame_ms", "rmse_vs_full", "pareto"})
    if (!col.contains(name)) throw DataError(csv.string() + ": line 1: no column '" + name + "'");

  std::vector<FrontPoint> front;
  for (int line_no = 2; std::getline(in, line); ++line_no) {
    if (line.empty()) continue;
    const auto f = split_csv(line);
    const auto field = [&](const char* name) -> const std::string& {
      const std::size_t i = col.at(name);
      if (i >= f.size())
        throw DataError(csv.string() + ": line " + std::to_string(line_no) +
                        ": no value for column '" + name + "'");
      return f[i];
    };
    const auto number = [&](const char* name) {
      const std::string& s = field(name);
      std::size_t used = 0;
      double v = 0.0;
      try {
        v = std::stod(s, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != s.size())
        throw DataError(csv.string() + ": line " + std::to_string(line_no) + ": column '" + name +
                        "': expected a number, got '" + s + "'");
      return v;
    };
    if (number("pareto") != 1.0) continue;
    FrontPoint p;
    p.renderer = field("renderer");
    p.device = field("device");
    p.samples_per_cell = number("samples_per_cell");
    p.target = field("target");
    p.sampling = field("sampling");
    p.max_level = static_cast<int>(number("max_level"));
    p.size = static_cast<int>(number("size"));
    p.volume_precision = field("volume_precision");
    p.frame_ms = number("frame_ms");
    p.rmse_vs_full = number("rmse_vs_full");
    if (p.size <= 0 || !(p.frame_ms >= 0.0))
      throw DataError(csv.string() + ": line " + std::to_string(line_no) +
                      ": size and frame_ms must be positive");
    front.push_back(std::move(p));
  }
  return front;
}

std::optional<BudgetChoice> choose_for_budget(const std::vector<FrontPoint>& front,
                                              const std::string& device, int width, int height,
                                              double budget_ms) {
  std::optional<BudgetChoice> best, fastest;
  for (const FrontPoint& p : front) {
    if (p.renderer != "cpu" && p.device != device) continue;
    const double pixels = static_cast<double>(width) * static_cast<double>(height);
    const double ms =
        p.frame_ms * pixels / (static_cast<double>(p.size) * static_cast<double>(p.size));
    if (!fastest || ms < fastest->predicted_ms) fastest = BudgetChoice{p, ms, false};
    if (ms <= budget_ms &&
        (!best || p.rmse_vs_full < best->point.rmse_vs_full ||
         (p.rmse_vs_full == best->point.rmse_vs_full && ms < best->predicted_ms)))
      best = BudgetChoice{p, ms, true};
  }
  return best ? best : fastest;
}

void apply(const FrontPoint& p, Scene& scene) {
  scene.renderer.name = parse_renderer_kind(p.renderer, "accuracy front: renderer");
  scene.frame.max_level = p.max_level;
  scene.frame.sampling = parse_sampling(p.sampling);
  if (scene.renderer.name == RendererKind::Vulkan) {
    scene.frame.samples_per_cell = p.samples_per_cell;
    scene.renderer.target = parse_target_format(p.target, "accuracy front: target");
    // The CSV names the grid images' format (float32 | float16), the scene its precision.
    scene.renderer.volume_precision =
        p.volume_precision == "float16" ? VolumePrecision::Half : VolumePrecision::Float;
  } else {
    scene.renderer.cpu_integration = CpuIntegration::Exact;
  }
}

} // namespace amrvr::render
