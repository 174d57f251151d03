#include "io/athena/athena_reader.hpp"

#include "amr/box_index.hpp"
#include "amr/validate.hpp"
#include "core/error.hpp"
#include "io/hdf5/hdf5_file.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace amrvr::io {
namespace {

constexpr std::int64_t kMaxBlocks = std::int64_t{1} << 24;
// The kd-tree works in the finest level's index space, in int.
constexpr std::int64_t kMaxFineCells = std::int64_t{1} << 30;

struct Variable {
  std::string dataset; // "prim", "cons", …
  std::int64_t index;  // within the dataset's first dimension
};

class AthenaSource : public amr::GridSource {
public:
  AthenaSource(std::shared_ptr<const hdf5::File> file, std::vector<Variable> variables,
               std::vector<std::vector<std::int64_t>> block_of, amr::IntVect block_size)
      : file_(std::move(file)), variables_(std::move(variables)), block_of_(std::move(block_of)),
        size_(block_size) {}

  std::vector<double> read(amr::GridRef g, int component) const override {
    const Variable& v = variables_.at(static_cast<std::size_t>(component));
    const std::int64_t b =
        block_of_.at(static_cast<std::size_t>(g.level)).at(static_cast<std::size_t>(g.index));
    // [nvar][nb][nx3][nx2][nx1] in C order: one block's cells come out x fastest.
    return file_->read_block(v.dataset, {v.index, b, 0, 0, 0},
                             {1, 1, size_[2], size_[1], size_[0]});
  }

private:
  std::shared_ptr<const hdf5::File> file_;
  std::vector<Variable> variables_;
  std::vector<std::vector<std::int64_t>> block_of_; // [level][grid] -> block index in the file
  amr::IntVect size_;
};

std::string triple(const std::vector<std::int64_t>& v) {
  return "(" + std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " + std::to_string(v[2]) +
         ")";
}

// Names are printed and matched by --field: only printable ASCII, none empty, none twice.
void check_names(const hdf5::File& f, const std::string& object,
                 const std::vector<std::string>& names) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    const std::string at = object + "[" + std::to_string(i) + "]";
    if (n.empty()) f.fail(at, "expected a name, got an empty string");
    for (std::size_t k = 0; k < n.size(); ++k)
      if (n[k] < 0x20 || n[k] > 0x7e)
        f.fail(at, "expected a name of printable ASCII, got a byte " +
                       std::to_string(static_cast<unsigned char>(n[k])) + " at position " +
                       std::to_string(k));
    if (!seen.insert(n).second) f.fail(at, "expected a name used once, got '" + n + "' again");
  }
}

} // namespace

bool is_athena_path(const std::filesystem::path& path) {
  return path.extension() == ".athdf";
}

amr::Hierarchy read_athena(const std::filesystem::path& path) {
  auto file = std::make_shared<const hdf5::File>(path);
  const hdf5::File& f = *file;

  const std::string coordinates = f.attribute_string("/", "Coordinates");
  if (coordinates != "cartesian")
    f.fail(
        "attribute Coordinates",
        "expected cartesian (curvilinear and relativistic coordinates are not supported), got '" +
            coordinates + "'");
  const std::int64_t nb = f.attribute_int("/", "NumMeshBlocks");
  if (nb < 1 || nb > kMaxBlocks)
    f.fail("attribute NumMeshBlocks",
           "expected 1.." + std::to_string(kMaxBlocks) + " blocks, got " + std::to_string(nb));
  const std::vector<std::int64_t> block = f.attribute_ints("/", "MeshBlockSize", 3);
  const std::vector<std::int64_t> root = f.attribute_ints("/", "RootGridSize", 3);
  for (const auto& [name, v] : {std::pair{"MeshBlockSize", &block}, {"RootGridSize", &root}}) {
    if ((*v)[1] == 1 || (*v)[2] == 1)
      f.fail(std::string("attribute ") + name,
             "expected a 3D file (more than one cell along x2 and x3; 1D and 2D files are not "
             "supported), got " +
                 triple(*v));
    for (int d = 0; d < 3; ++d)
      if ((*v)[static_cast<std::size_t>(d)] < 2 ||
          (*v)[static_cast<std::size_t>(d)] > kMaxFineCells)
        f.fail(std::string("attribute ") + name, "expected 2.." + std::to_string(kMaxFineCells) +
                                                     " cells along each axis, got " + triple(*v));
  }
  if (block[0] * block[1] * block[2] > (std::int64_t{1} << 27))
    f.fail("attribute MeshBlockSize",
           "expected at most 2^27 cells per block, got " + triple(block));
  std::array<std::int64_t, 3> blocks_per_axis{};
  for (std::size_t d = 0; d < 3; ++d) {
    if (root[d] % block[d] != 0)
      f.fail("attribute RootGridSize", "expected a multiple of MeshBlockSize " + triple(block) +
                                           " along each axis, got " + triple(root));
    blocks_per_axis[d] = root[d] / block[d];
  }
  amr::Hierarchy h;
  h.name = path.string();
  h.kind = amr::HierarchyKind::LeafOnly;
  for (int d = 0; d < 3; ++d) {
    const std::string name = "RootGridX" + std::to_string(d + 1);
    const std::vector<double> x = f.attribute_doubles("/", name, 3);
    if (!(std::isfinite(x[0]) && std::isfinite(x[1]) && x[0] < x[1]))
      f.fail("attribute " + name, "expected finite min < max, got " + std::to_string(x[0]) + ", " +
                                      std::to_string(x[1]));
    if (x[2] != 1.0)
      f.fail("attribute " + name,
             "expected ratio 1 (uniform spacing; logarithmic and other non-uniform spacings are "
             "not supported), got " +
                 std::to_string(x[2]));
    h.prob_lo[d] = x[0];
    h.prob_hi[d] = x[1];
  }
  const std::int64_t max_level = f.attribute_int("/", "MaxLevel");
  const std::int64_t root_max = std::max({root[0], root[1], root[2]});
  if (max_level < 0 || max_level > 30 || (root_max << max_level) > kMaxFineCells)
    f.fail("attribute MaxLevel", "expected 0..30 with RootGridSize · 2^MaxLevel at most " +
                                     std::to_string(kMaxFineCells) + " cells along an axis, got " +
                                     std::to_string(max_level));
  h.time = f.attribute_double("/", "Time");

  const std::vector<std::string> datasets = f.attribute_strings("/", "DatasetNames");
  if (datasets.empty() || datasets.size() > 1024)
    f.fail("attribute DatasetNames",
           "expected 1..1024 names, got " + std::to_string(datasets.size()));
  check_names(f, "attribute DatasetNames", datasets);
  const std::vector<std::int64_t> counts = f.attribute_ints("/", "NumVariables", datasets.size());
  const std::vector<std::string> names = f.attribute_strings("/", "VariableNames");
  check_names(f, "attribute VariableNames", names);
  std::vector<Variable> variables;
  const std::vector<std::int64_t> cells{block[2], block[1], block[0]};
  for (std::size_t k = 0; k < datasets.size(); ++k) {
    const std::string& ds = datasets[k];
    if (counts[k] < 1 || counts[k] > 4096)
      f.fail("attribute NumVariables[" + std::to_string(k) + "]",
             "expected 1..4096 variables in " + ds + ", got " + std::to_string(counts[k]));
    if (!f.has(ds))
      f.fail(ds, "expected the dataset (DatasetNames[" + std::to_string(k) + "]), got none");
    const std::vector<std::int64_t> want{counts[k], nb, cells[0], cells[1], cells[2]};
    const std::vector<std::int64_t> got = f.shape(ds);
    if (got != want) {
      auto text = [](const std::vector<std::int64_t>& s) {
        std::string t = "[";
        for (std::size_t i = 0; i < s.size(); ++i)
          t += (i ? ", " : "") + std::to_string(s[i]);
        return t + "]";
      };
      f.fail(ds, "expected shape " + text(want) +
                     " ([NumVariables][NumMeshBlocks][nx3][nx2][nx1]), got " + text(got));
    }
    if (!f.is_float(ds)) f.fail(ds, "expected floats (float32 or float64)");
    for (std::int64_t j = 0; j < counts[k]; ++j)
      variables.push_back({ds, j});
  }
  if (variables.size() != names.size())
    f.fail("attribute VariableNames", "expected " + std::to_string(variables.size()) +
                                          " names (the sum of NumVariables), got " +
                                          std::to_string(names.size()));
  h.fields = names;

  const std::vector<std::int64_t> levels = f.read_int_array("Levels", {nb});
  const std::vector<std::int64_t> locations = f.read_int_array("LogicalLocations", {nb, 3});
  for (std::int64_t l = 0; l <= max_level; ++l) {
    amr::Level level;
    for (int d = 0; d < 3; ++d)
      level.domain.hi[d] = static_cast<int>((root[static_cast<std::size_t>(d)] << l) - 1);
    level.ratio_to_next = l < max_level ? 2 : 0;
    h.levels.push_back(std::move(level));
  }
  std::vector<std::vector<std::int64_t>> block_of(h.levels.size());
  std::vector<amr::Box> fine_boxes; // every block in the finest level's index space
  fine_boxes.reserve(static_cast<std::size_t>(nb));
  for (std::int64_t b = 0; b < nb; ++b) {
    const std::int64_t l = levels[static_cast<std::size_t>(b)];
    if (l < 0 || l > max_level)
      f.fail("Levels[" + std::to_string(b) + "]",
             "expected 0..MaxLevel = " + std::to_string(max_level) + ", got " + std::to_string(l));
    amr::Box box;
    for (std::size_t d = 0; d < 3; ++d) {
      const std::int64_t loc = locations[static_cast<std::size_t>(3 * b) + d];
      const std::int64_t n = blocks_per_axis[d] << l;
      if (loc < 0 || loc >= n)
        f.fail("LogicalLocations[" + std::to_string(b) + "]",
               "expected 0.." + std::to_string(n - 1) + " along x" + std::to_string(d + 1) +
                   " for a block of level " + std::to_string(l) + ", got " + std::to_string(loc));
      box.lo[static_cast<int>(d)] = static_cast<int>(loc * block[d]);
      box.hi[static_cast<int>(d)] = static_cast<int>((loc + 1) * block[d] - 1);
    }
    auto& grids = h.levels[static_cast<std::size_t>(l)].grids;
    block_of[static_cast<std::size_t>(l)].push_back(b);
    grids.push_back({box, {}});
    fine_boxes.push_back(box.refine(1 << (max_level - l)));
  }
  // The faces must be where the block's location puts them: a file that disagrees has spacing
  // amrvr cannot represent (or a corrupt table).
  for (int d = 0; d < 3; ++d) {
    const std::string name = "x" + std::to_string(d + 1) + "f";
    const std::int64_t n = block[static_cast<std::size_t>(d)];
    const std::vector<double> faces = f.read_double_array(name, {nb, n + 1});
    const double width = h.prob_hi[d] - h.prob_lo[d];
    const double fine_cells = static_cast<double>(root[static_cast<std::size_t>(d)] << max_level);
    for (std::int64_t b = 0; b < nb; ++b) {
      const std::int64_t l = levels[static_cast<std::size_t>(b)];
      const double dx = width / static_cast<double>(root[static_cast<std::size_t>(d)] << l);
      // float32 faces: a few units in the last place of the coordinates, far below a cell.
      const double tol = 1e-3 * width / fine_cells +
                         1e-6 * std::max(std::abs(h.prob_lo[d]), std::abs(h.prob_hi[d]));
      const double lo = fine_boxes[static_cast<std::size_t>(b)].lo[d] / fine_cells;
      for (std::int64_t i = 0; i <= n; ++i) {
        const double want = h.prob_lo[d] + lo * width + static_cast<double>(i) * dx;
        const double got = faces[static_cast<std::size_t>(b * (n + 1) + i)];
        if (!(std::abs(got - want) <= tol))
          f.fail(name + "[" + std::to_string(b) + "][" + std::to_string(i) + "]",
                 "expected the face at " + std::to_string(want) + " (block of level " +
                     std::to_string(l) + " at LogicalLocations " +
                     triple({locations[static_cast<std::size_t>(3 * b)],
                             locations[static_cast<std::size_t>(3 * b + 1)],
                             locations[static_cast<std::size_t>(3 * b + 2)]}) +
                     ", uniform spacing), got " + std::to_string(got));
      }
    }
  }
  // Athena++ stores leaves only: two blocks sharing a cell (of the same or of different levels)
  // mean a corrupt tree, which "the finest wins" would hide.
  const amr::BoxIndex index(fine_boxes);
  for (std::int64_t b = 0; b < nb; ++b)
    for (const int other : index.intersecting(fine_boxes[static_cast<std::size_t>(b)]))
      if (other != b) {
        auto where = [&](std::int64_t i) {
          return "block " + std::to_string(i) + " (level " +
                 std::to_string(levels[static_cast<std::size_t>(i)]) + " at " +
                 triple({locations[static_cast<std::size_t>(3 * i)],
                         locations[static_cast<std::size_t>(3 * i + 1)],
                         locations[static_cast<std::size_t>(3 * i + 2)]}) +
                 ")";
        };
        f.fail("LogicalLocations[" + std::to_string(std::min<std::int64_t>(b, other)) + "]",
               "expected leaf blocks that do not overlap, got " +
                   where(std::min<std::int64_t>(b, other)) + " overlapping " +
                   where(std::max<std::int64_t>(b, other)));
      }
  const std::vector<std::string> v = amr::find_violations(h, 1);
  if (!v.empty())
    f.fail("LogicalLocations", "expected leaf blocks that cover the root grid, got " + v[0]);
  h.set_source(std::make_shared<AthenaSource>(
      std::move(file), std::move(variables), std::move(block_of),
      amr::IntVect{static_cast<int>(block[0]), static_cast<int>(block[1]),
                   static_cast<int>(block[2])}));
  return h;
}

} // namespace amrvr::io
