#include "io/chombo/chombo_reader.hpp"

#include "amr/validate.hpp"
#include "core/error.hpp"
#include "io/hdf5/hdf5_file.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace amrvr::io {
namespace {

constexpr const char* kData = "data:datatype=0";
constexpr const char* kOffsets = "data:offsets=0";

struct ChomboLevel {
  std::string group;                 // "level_N"
  amr::IntVect ghost{0, 0, 0};       // around every box
  std::vector<std::int64_t> offsets; // nboxes + 1: where each box's components start
};

class ChomboSource : public amr::GridSource {
public:
  ChomboSource(std::shared_ptr<const hdf5::File> file, std::vector<ChomboLevel> levels,
               std::vector<std::vector<amr::Box>> boxes)
      : file_(std::move(file)), levels_(std::move(levels)), boxes_(std::move(boxes)) {}

  std::vector<double> read(amr::GridRef g, int component) const override {
    const ChomboLevel& l = levels_.at(static_cast<std::size_t>(g.level));
    const amr::Box& box =
        boxes_.at(static_cast<std::size_t>(g.level)).at(static_cast<std::size_t>(g.index));
    const amr::IntVect n = box.size();
    const amr::IntVect& gh = l.ghost;
    const std::int64_t gx = n[0] + 2 * gh[0], gy = n[1] + 2 * gh[1], gz = n[2] + 2 * gh[2];
    const std::int64_t grown = gx * gy * gz;
    const std::vector<double> all = file_->read_doubles(
        l.group + "/" + kData, l.offsets[static_cast<std::size_t>(g.index)] + component * grown,
        grown);
    std::vector<double> out(static_cast<std::size_t>(box.num_cells()));
    std::size_t k = 0;
    for (std::int64_t z = 0; z < n[2]; ++z)
      for (std::int64_t y = 0; y < n[1]; ++y)
        for (std::int64_t x = 0; x < n[0]; ++x)
          out[k++] =
              all[static_cast<std::size_t>((x + gh[0]) + gx * ((y + gh[1]) + gy * (z + gh[2])))];
    return out;
  }

private:
  std::shared_ptr<const hdf5::File> file_;
  std::vector<ChomboLevel> levels_;
  std::vector<std::vector<amr::Box>> boxes_;
};

} // namespace

bool is_chombo_file(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path) || !hdf5::has_hdf5_signature(path)) return false;
  try {
    return hdf5::File(path).has("Chombo_global");
  } catch (const DataError&) {
    return false;
  }
}

amr::Hierarchy read_chombo(const std::filesystem::path& path) {
  auto file = std::make_shared<const hdf5::File>(path);
  const hdf5::File& f = *file;
  if (!f.has("Chombo_global"))
    f.fail("Chombo_global",
           "expected the group of a Chombo file (the HDF5 layout amrvr reads), got none");
  const std::int64_t dim = f.attribute_int("Chombo_global", "SpaceDim");
  if (dim != 3)
    f.fail("Chombo_global attribute SpaceDim",
           "expected 3 (1D and 2D files are not supported), got " + std::to_string(dim));
  const std::int64_t num_levels = f.attribute_int("/", "num_levels");
  if (num_levels < 1 || num_levels > 64)
    f.fail("attribute num_levels", "expected 1..64, got " + std::to_string(num_levels));
  const std::int64_t num_components = f.attribute_int("/", "num_components");
  if (num_components < 1 || num_components > 4096)
    f.fail("attribute num_components", "expected 1..4096, got " + std::to_string(num_components));

  amr::Hierarchy h;
  h.name = path.string();
  for (std::int64_t c = 0; c < num_components; ++c) {
    std::string name = f.attribute_string("/", "component_" + std::to_string(c));
    // Names are printed and matched by --field: refuse bytes that would print as garbage.
    const auto bad =
        std::find_if(name.begin(), name.end(), [](char ch) { return ch < 0x20 || ch > 0x7e; });
    if (name.empty() || bad != name.end())
      f.fail("attribute component_" + std::to_string(c),
             name.empty() ? std::string("expected a name, got an empty string")
                          : "expected a name of printable ASCII, got a byte " +
                                std::to_string(static_cast<unsigned char>(*bad)) + " at position " +
                                std::to_string(bad - name.begin()));
    h.fields.push_back(std::move(name));
  }
  if (f.has_attribute("/", "time"))
    h.time = f.attribute_double("/", "time");
  else if (f.has_attribute("level_0", "time"))
    h.time = f.attribute_double("level_0", "time");

  std::vector<ChomboLevel> levels;
  std::vector<std::vector<amr::Box>> boxes;
  double dx0 = 0.0, dx_prev = 0.0;
  for (std::int64_t l = 0; l < num_levels; ++l) {
    ChomboLevel cl;
    cl.group = "level_" + std::to_string(l);
    const std::string& g = cl.group;
    if (!f.has(g))
      f.fail(g, "expected the group (num_levels is " + std::to_string(num_levels) + "), got none");
    const double dx = f.attribute_double(g, "dx");
    if (!(dx > 0.0) || !std::isfinite(dx))
      f.fail(g + " attribute dx", "expected a positive cell size, got " + std::to_string(dx));
    const std::int64_t ratio = f.attribute_int(g, "ref_ratio");
    amr::Level level;
    level.domain = f.attribute_box(g, "prob_domain");
    if (level.domain.empty()) f.fail(g + " attribute prob_domain", "expected a non-empty box");
    if (l + 1 < num_levels) {
      if (ratio < 2 || ratio > 1024)
        f.fail(g + " attribute ref_ratio",
               "expected an integer ratio 2..1024 to the next level, got " + std::to_string(ratio));
      level.ratio_to_next = static_cast<int>(ratio);
    }
    if (l == 0) {
      dx0 = dx;
    } else {
      const amr::Level& coarse = h.levels.back();
      const amr::Box expect = coarse.domain.refine(coarse.ratio_to_next);
      if (level.domain.lo != expect.lo || level.domain.hi != expect.hi)
        f.fail(g + " attribute prob_domain",
               "expected " + expect.str() + " (level " + std::to_string(l - 1) +
                   "'s refined by its ref_ratio), got " + level.domain.str());
      if (std::abs(dx * coarse.ratio_to_next - dx_prev) > 1e-6 * dx_prev)
        f.fail(g + " attribute dx",
               "expected level " + std::to_string(l - 1) + "'s dx / ref_ratio = " +
                   std::to_string(dx_prev / coarse.ratio_to_next) + ", got " + std::to_string(dx));
    }
    dx_prev = dx;

    if (f.has_attribute(g + "/data_attributes", "outputGhost")) {
      const auto gh = f.attribute_ints(g + "/data_attributes", "outputGhost", 3);
      for (int d = 0; d < 3; ++d) {
        if (gh[static_cast<std::size_t>(d)] < 0 || gh[static_cast<std::size_t>(d)] > 64)
          f.fail(g + "/data_attributes attribute outputGhost",
                 "expected 0..64 ghost cells, got " +
                     std::to_string(gh[static_cast<std::size_t>(d)]));
        cl.ghost[d] = static_cast<int>(gh[static_cast<std::size_t>(d)]);
      }
    }
    std::vector<amr::Box> level_boxes = f.read_boxes(g + "/boxes");
    // What each box holds: all components over the box grown by the ghost cells.
    std::vector<std::int64_t> sizes;
    sizes.reserve(level_boxes.size());
    for (std::size_t i = 0; i < level_boxes.size(); ++i) {
      const amr::Box& b = level_boxes[i];
      if (b.empty() || !level.domain.contains(b))
        f.fail(g + "/boxes[" + std::to_string(i) + "]",
               "expected a non-empty box inside prob_domain " + level.domain.str() + ", got " +
                   b.str());
      std::int64_t n = num_components;
      for (int d = 0; d < 3; ++d)
        n *= b.length(d) + 2 * cl.ghost[d];
      sizes.push_back(n);
    }
    const std::string data = g + "/" + kData;
    const std::int64_t data_length = f.length(data);
    if (!f.is_float(data)) f.fail(data, "expected floats (float32 or float64)");
    if (f.has(g + "/" + kOffsets)) {
      cl.offsets = f.read_ints(g + "/" + kOffsets);
      if (cl.offsets.size() != level_boxes.size() + 1)
        f.fail(g + "/" + kOffsets, "expected " + std::to_string(level_boxes.size() + 1) +
                                       " entries (boxes + 1), got " +
                                       std::to_string(cl.offsets.size()));
      for (std::size_t i = 0; i < sizes.size(); ++i)
        if (cl.offsets[i] < 0 || cl.offsets[i + 1] - cl.offsets[i] != sizes[i])
          f.fail(g + "/" + kOffsets + "[" + std::to_string(i) + "]",
                 "expected box " + std::to_string(i) + " to hold " + std::to_string(sizes[i]) +
                     " values (components × cells with ghosts), got offsets " +
                     std::to_string(cl.offsets[i]) + ".." + std::to_string(cl.offsets[i + 1]));
    } else {
      cl.offsets.assign(1, 0);
      for (const std::int64_t n : sizes)
        cl.offsets.push_back(cl.offsets.back() + n);
    }
    if (cl.offsets.back() > data_length)
      f.fail(data, "expected at least " + std::to_string(cl.offsets.back()) +
                       " values for the level's boxes, got " + std::to_string(data_length));
    for (const amr::Box& b : level_boxes)
      level.grids.push_back({b, {}});
    boxes.push_back(std::move(level_boxes));
    h.levels.push_back(std::move(level));
    levels.push_back(std::move(cl));
  }
  const amr::Box& d0 = h.levels[0].domain;
  for (int d = 0; d < 3; ++d) {
    h.prob_lo[d] = dx0 * d0.lo[d];
    h.prob_hi[d] = dx0 * (d0.hi[d] + 1);
  }
  amr::validate(h);
  h.set_source(
      std::make_shared<ChomboSource>(std::move(file), std::move(levels), std::move(boxes)));
  return h;
}

} // namespace amrvr::io
