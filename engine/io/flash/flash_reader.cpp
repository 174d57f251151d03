#include "io/flash/flash_reader.hpp"

#include "amr/validate.hpp"
#include "core/error.hpp"
#include "io/hdf5/hdf5_file.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace amrvr::io {
namespace {

constexpr int kGidParent = 6;
constexpr int kGidChildren = 7; // 8 entries from here
constexpr int kGidColumns = 15;
constexpr int kMaxBlockCells = 4096; // per axis
constexpr std::int64_t kMaxBlocks = std::int64_t{1} << 24;

std::string num(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.10g", v);
  return s;
}

// The {name, value} tables, runtime parameters after scalars so that they win (yt's order).
class Parameters {
public:
  explicit Parameters(const hdf5::File& f) {
    for (const char* table : {"integer scalars", "real scalars", "integer runtime parameters",
                              "real runtime parameters"})
      if (f.has(table))
        for (auto& [name, value] : f.read_name_values(table))
          values_[name] = {value, table};
  }
  [[nodiscard]] std::optional<double> get(const std::string& name) const {
    const auto it = values_.find(name);
    if (it == values_.end()) return std::nullopt;
    return it->second.value;
  }
  // Where a parameter came from, for messages ("integer scalars nxb").
  [[nodiscard]] std::string where(const std::string& name) const {
    const auto it = values_.find(name);
    return (it == values_.end() ? std::string("integer scalars") : it->second.table) + " " + name;
  }

private:
  struct Value {
    double value;
    std::string table;
  };
  std::map<std::string, Value> values_;
};

class FlashSource : public amr::GridSource {
public:
  FlashSource(std::shared_ptr<const hdf5::File> file, std::vector<std::string> variables,
              std::vector<std::vector<std::int64_t>> blocks, amr::IntVect cells)
      : file_(std::move(file)), variables_(std::move(variables)), blocks_(std::move(blocks)),
        cells_(cells) {}

  std::vector<double> read(amr::GridRef g, int component) const override {
    const std::int64_t b =
        blocks_.at(static_cast<std::size_t>(g.level)).at(static_cast<std::size_t>(g.index));
    // [block][z][y][x] in C order is x fastest, the order a GridSource returns.
    return file_->read_block(variables_.at(static_cast<std::size_t>(component)), {b, 0, 0, 0},
                             {1, cells_[2], cells_[1], cells_[0]});
  }

private:
  std::shared_ptr<const hdf5::File> file_;
  std::vector<std::string> variables_;
  std::vector<std::vector<std::int64_t>> blocks_; // per level and grid: the block number
  amr::IntVect cells_;                            // nxb, nyb, nzb
};

std::string lower_trimmed(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())))
    s.pop_back();
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

void require_dataset(const hdf5::File& f, const std::string& name) {
  if (!f.has(name)) f.fail(name, "expected the dataset of a FLASH file, got none");
}

amr::IntVect block_cells(const hdf5::File& f, const Parameters& p) {
  amr::IntVect n{};
  const char* names[3] = {"nxb", "nyb", "nzb"};
  for (int d = 0; d < 3; ++d) {
    const std::optional<double> v = p.get(names[d]);
    if (!v)
      f.fail(std::string("integer scalars ") + names[d],
             "expected the cells per block (in integer scalars or integer runtime parameters), "
             "got none");
    if (*v == 1 && d > 0)
      f.fail(p.where(names[d]),
             "expected more than 1 cell (1D and 2D files are not supported), got 1");
    if (!(*v >= 2 && *v <= kMaxBlockCells) || std::fmod(*v, 2.0) != 0.0)
      f.fail(p.where(names[d]), "expected an even number of cells 2.." +
                                    std::to_string(kMaxBlockCells) + ", got " + num(*v));
    n[d] = static_cast<int>(*v);
  }
  return n;
}

void check_geometry(const hdf5::File& f, const Parameters& p) {
  if (const auto dim = p.get("dimensionality"); dim && *dim != 3)
    f.fail(p.where("dimensionality"),
           "expected 3 (1D and 2D files are not supported), got " + num(*dim));
  const char* table = "string runtime parameters";
  if (!f.has(table)) return;
  for (const auto& [name, value] : f.read_name_strings(table))
    if (name == "geometry" && lower_trimmed(value) != "cartesian")
      f.fail(std::string(table) + " geometry",
             "expected cartesian (curvilinear coordinates are not supported), got " +
                 lower_trimmed(value));
}

std::vector<std::string> variable_names(const hdf5::File& f) {
  const std::vector<std::int64_t> shape = f.shape("unknown names");
  if (shape.empty() || shape.size() > 2 || (shape.size() == 2 && shape[1] != 1))
    f.fail("unknown names", "expected [nvar][1] strings, got rank " + std::to_string(shape.size()));
  std::vector<std::string> names = f.read_strings("unknown names");
  if (names.empty() || names.size() > 4096)
    f.fail("unknown names", "expected 1..4096 variables, got " + std::to_string(names.size()));
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    const auto bad =
        std::find_if(n.begin(), n.end(), [](char ch) { return ch <= 0x20 || ch > 0x7e; });
    // A name is also the name of the variable's dataset and what --field matches.
    if (n.empty() || bad != n.end())
      f.fail("unknown names[" + std::to_string(i) + "]",
             n.empty() ? std::string("expected a name, got an empty string")
                       : "expected a name of printable ASCII without blanks, got a byte " +
                             std::to_string(static_cast<unsigned char>(*bad)) + " at position " +
                             std::to_string(bad - n.begin()));
  }
  return names;
}

std::string leaf_only(const std::string& what) {
  return "expected " + what +
         " (files of leaf blocks only, without their parents, are not read yet)";
}

} // namespace

bool is_flash_file(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path) || !hdf5::has_hdf5_signature(path)) return false;
  try {
    const hdf5::File f(path);
    return f.has("unknown names") && f.has("refine level");
  } catch (const DataError&) {
    return false;
  }
}

amr::Hierarchy read_flash(const std::filesystem::path& path) {
  auto file = std::make_shared<const hdf5::File>(path);
  const hdf5::File& f = *file;
  for (const char* name : {"unknown names", "refine level", "node type", "bounding box",
                           "block size", "coordinates", "gid"})
    require_dataset(f, name);
  const Parameters params(f);
  check_geometry(f, params);
  const amr::IntVect cells = block_cells(f, params);

  const std::vector<std::int64_t> level_shape = f.shape("refine level");
  if (level_shape.size() != 1 || level_shape[0] < 1 || level_shape[0] > kMaxBlocks)
    f.fail("refine level", "expected [nb] with 1.." + std::to_string(kMaxBlocks) + " blocks");
  const std::int64_t nb = level_shape[0];
  const std::vector<std::int64_t> refine = f.read_int_array("refine level", {nb});
  const std::vector<std::int64_t> node = f.read_int_array("node type", {nb});
  const std::vector<double> bbox = f.read_double_array("bounding box", {nb, 3, 2});
  const std::vector<double> size = f.read_double_array("block size", {nb, 3});
  const std::vector<double> centre = f.read_double_array("coordinates", {nb, 3});
  const std::vector<std::int64_t> gid = f.read_int_array("gid", {nb, kGidColumns});
  const auto at = [](std::int64_t b) { return static_cast<std::size_t>(b); };
  const auto lo_of = [&](std::int64_t b, int d) { return bbox[at(b * 6 + d * 2)]; };
  const auto hi_of = [&](std::int64_t b, int d) { return bbox[at(b * 6 + d * 2 + 1)]; };
  const auto block = [](std::int64_t b) { return "[" + std::to_string(b) + "]"; };

  // The root blocks give the domain and the block size of refine level 1.
  int max_level = 0;
  std::int64_t first_root = -1, roots = 0;
  for (std::int64_t b = 0; b < nb; ++b) {
    if (refine[at(b)] < 1 || refine[at(b)] > 30)
      f.fail("refine level" + block(b), "expected 1..30, got " + std::to_string(refine[at(b)]));
    max_level = std::max(max_level, static_cast<int>(refine[at(b)]) - 1);
    if (refine[at(b)] == 1) {
      if (first_root < 0) first_root = b;
      ++roots;
    }
  }
  if (first_root < 0) f.fail("refine level", leaf_only("blocks of refine level 1") + ", got none");
  amr::Vec3d root_size, dlo, dhi;
  for (int d = 0; d < 3; ++d) {
    root_size[d] = hi_of(first_root, d) - lo_of(first_root, d);
    dlo[d] = lo_of(first_root, d);
    dhi[d] = hi_of(first_root, d);
    if (!(root_size[d] > 0) || !std::isfinite(root_size[d]))
      f.fail("bounding box" + block(first_root), "expected a block of positive size, got " +
                                                     num(root_size[d]) + " along axis " +
                                                     std::to_string(d));
  }
  for (std::int64_t b = 0; b < nb; ++b)
    if (refine[at(b)] == 1)
      for (int d = 0; d < 3; ++d) {
        dlo[d] = std::min(dlo[d], lo_of(b, d));
        dhi[d] = std::max(dhi[d], hi_of(b, d));
      }
  amr::IntVect nroot{};
  std::int64_t lattice = 1;
  for (int d = 0; d < 3; ++d) {
    const double n = (dhi[d] - dlo[d]) / root_size[d];
    if (!(n >= 0.5 && n < 1e6))
      f.fail("bounding box", "expected root blocks spanning a finite domain, got " + num(n) +
                                 " root blocks along axis " + std::to_string(d));
    nroot[d] = static_cast<int>(std::llround(n));
    // Cells along an axis of the finest level must fit an index box's int.
    if ((static_cast<std::int64_t>(nroot[d]) * cells[d]) << max_level > (std::int64_t{1} << 30))
      f.fail("refine level", "expected at most 2^30 cells along an axis of the finest level, got " +
                                 std::to_string(nroot[d]) + " root blocks × " +
                                 std::to_string(cells[d]) + " cells × 2^" +
                                 std::to_string(max_level));
    lattice *= nroot[d];
  }
  if (roots != lattice)
    f.fail("refine level",
           leaf_only(std::to_string(nroot[0]) + " × " + std::to_string(nroot[1]) + " × " +
                     std::to_string(nroot[2]) + " root blocks covering the domain") +
               ", got " + std::to_string(roots));

  // Each block on its level's block lattice; from here on only the integer boxes count.
  std::vector<amr::Box> boxes(at(nb));
  for (std::int64_t b = 0; b < nb; ++b) {
    const int l = static_cast<int>(refine[at(b)]) - 1;
    const double scale = std::ldexp(1.0, -l);
    for (int d = 0; d < 3; ++d) {
      const double w = root_size[d] * scale;
      const double width = hi_of(b, d) - lo_of(b, d);
      if (!(std::abs(width - w) <= 1e-6 * w)) {
        const double levels = std::log2(root_size[d] / width);
        f.fail("refine level" + block(b),
               "expected the level of a block " + num(width) + " wide along axis " +
                   std::to_string(d) + " (bounding box" + block(b) + "; root blocks are " +
                   num(root_size[d]) + "), which is " +
                   (std::isfinite(levels) ? num(levels + 1) : std::string("none")) + ", got " +
                   std::to_string(l + 1));
      }
      if (!(std::abs(size[at(b * 3 + d)] - width) <= 1e-6 * w))
        f.fail("block size" + block(b), "expected " + num(width) + " (bounding box" + block(b) +
                                            ") along axis " + std::to_string(d) + ", got " +
                                            num(size[at(b * 3 + d)]));
      if (!(std::abs(centre[at(b * 3 + d)] - (lo_of(b, d) + 0.5 * width)) <= 1e-6 * w))
        f.fail("coordinates" + block(b), "expected the block's centre " +
                                             num(lo_of(b, d) + 0.5 * width) + " (bounding box" +
                                             block(b) + ") along axis " + std::to_string(d) +
                                             ", got " + num(centre[at(b * 3 + d)]));
      const double q = (lo_of(b, d) - dlo[d]) / w;
      const double i = std::round(q);
      // A corner off the lattice by more than float noise is a broken file, not rounding.
      if (!(std::abs(q - i) <= 1e-3) || i < 0 || i >= std::ldexp(nroot[d], l))
        f.fail("bounding box" + block(b),
               "expected a corner on refine level " + std::to_string(l + 1) +
                   "'s block lattice inside the domain (a multiple of " + num(w) + " from " +
                   num(dlo[d]) + "), got " + num(lo_of(b, d)) + " along axis " + std::to_string(d));
      boxes[at(b)].lo[d] = static_cast<int>(i) * cells[d];
      boxes[at(b)].hi[d] = boxes[at(b)].lo[d] + cells[d] - 1;
    }
  }

  // The tree in gid: every child one level finer inside its parent, and back.
  const auto entry = [&](std::int64_t b, int column) { return gid[at(b * kGidColumns + column)]; };
  const auto gid_name = [&](std::int64_t b, int column) {
    return "gid" + block(b) + "[" + std::to_string(column) + "]";
  };
  const auto lists_child = [&](std::int64_t p, std::int64_t c) {
    for (int k = 0; k < 8; ++k)
      if (entry(p, kGidChildren + k) == c + 1) return true;
    return false;
  };
  const auto check_number = [&](std::int64_t b, int column) {
    const std::int64_t v = entry(b, column);
    if (v != -1 && (v < 1 || v > nb))
      f.fail(gid_name(b, column), "expected a block number 1.." + std::to_string(nb) +
                                      " or -1 (none), got " + std::to_string(v));
    return v - 1; // 0-based, -2 for none
  };
  for (std::int64_t b = 0; b < nb; ++b) {
    int children = 0;
    for (int k = 0; k < 8; ++k) {
      const std::int64_t c = check_number(b, kGidChildren + k);
      if (c < 0) continue;
      ++children;
      if (refine[at(c)] != refine[at(b)] + 1 || !boxes[at(b)].refine(2).contains(boxes[at(c)]))
        f.fail(gid_name(b, kGidChildren + k),
               "expected a child on refine level " + std::to_string(refine[at(b)] + 1) +
                   " inside block " + std::to_string(b + 1) + ", got block " +
                   std::to_string(c + 1) + " on refine level " + std::to_string(refine[at(c)]));
      if (entry(c, kGidParent) != b + 1)
        f.fail(gid_name(c, kGidParent), "expected " + std::to_string(b + 1) +
                                            " (the block listing it as a child), got " +
                                            std::to_string(entry(c, kGidParent)));
    }
    if ((node[at(b)] == 1) != (children == 0))
      f.fail("node type" + block(b),
             std::string(children == 0 ? "expected 1 (a leaf: gid lists no children)"
                                       : "expected 2 or 3 (gid lists children)") +
                 ", got " + std::to_string(node[at(b)]));
    const std::int64_t p = check_number(b, kGidParent);
    if (refine[at(b)] > 1 && p < 0)
      f.fail(gid_name(b, kGidParent),
             leaf_only("the parent of a block on refine level " + std::to_string(refine[at(b)])) +
                 ", got -1");
    if (p >= 0 && !lists_child(p, b))
      f.fail(gid_name(b, kGidParent),
             "expected a parent that lists block " + std::to_string(b + 1) +
                 " among its children, got block " + std::to_string(p + 1));
  }

  std::vector<std::string> variables = variable_names(f);
  const std::vector<std::int64_t> var_shape{nb, cells[2], cells[1], cells[0]};
  for (const std::string& v : variables) {
    if (!f.has(v))
      f.fail(v, "expected the dataset of a variable listed in unknown names, got none");
    f.require_shape(v, var_shape); // [blocks][nzb][nyb][nxb]
    if (!f.is_float(v)) f.fail(v, "expected floats (float32 or float64)");
  }

  amr::Hierarchy h;
  h.name = path.string();
  h.fields = variables;
  if (const auto t = params.get("time")) h.time = *t;
  h.prob_lo = dlo;
  h.prob_hi = dhi;
  std::vector<std::vector<std::int64_t>> blocks(static_cast<std::size_t>(max_level + 1));
  h.levels.resize(static_cast<std::size_t>(max_level + 1));
  for (int l = 0; l <= max_level; ++l) {
    amr::Level& level = h.levels[static_cast<std::size_t>(l)];
    level.domain = amr::Box::from_size(
        {0, 0, 0}, {nroot[0] * cells[0] << l, nroot[1] * cells[1] << l, nroot[2] * cells[2] << l});
    level.ratio_to_next = l < max_level ? 2 : 0;
  }
  for (std::int64_t b = 0; b < nb; ++b) {
    const auto l = static_cast<std::size_t>(refine[at(b)] - 1);
    h.levels[l].grids.push_back({boxes[at(b)], {}});
    blocks[l].push_back(b);
  }
  amr::validate(h);
  h.set_source(std::make_shared<FlashSource>(std::move(file), std::move(variables),
                                             std::move(blocks), cells));
  return h;
}

} // namespace amrvr::io
