#include "io/enzo/enzo_writer.hpp"

#include "core/error.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/plotfile_header.hpp"

#include <array>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace amrvr::io {
namespace {

struct EnzoNode {
  amr::GridRef grid;
  int next_sibling = -1; // indices into the node list, -1: none
  int first_child = -1;
};

// The coarser grid each grid of level l (> 0) overlaps most, by index.
std::vector<int> enzo_parents(const amr::Hierarchy& h, int l) {
  const auto& fine = h.levels[static_cast<std::size_t>(l)].grids;
  const auto& coarse = h.levels[static_cast<std::size_t>(l - 1)].grids;
  const int r = h.levels[static_cast<std::size_t>(l - 1)].ratio_to_next;
  std::vector<int> out;
  out.reserve(fine.size());
  for (const amr::Grid& g : fine) {
    const amr::Box c = g.box.coarsen(r);
    int best = 0;
    std::int64_t most = -1;
    for (std::size_t i = 0; i < coarse.size(); ++i) {
      const std::int64_t n = c.intersect(coarse[i].box).num_cells();
      if (n > most) {
        most = n;
        best = static_cast<int>(i);
      }
    }
    out.push_back(best);
  }
  return out;
}

std::string enzo_ints3(const std::array<std::int64_t, 3>& v) {
  return std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]);
}

std::string enzo_reals3(const amr::Vec3d& v) {
  return format_real(v.x) + " " + format_real(v.y) + " " + format_real(v.z);
}

} // namespace

void write_enzo(const amr::Hierarchy& h, const fs::path& dir, const std::string& name, bool float32,
                int cpu_files) {
  const fs::path base = dir / name;
  AMRVR_ASSERT(h.source() != nullptr && h.num_levels() > 0 && cpu_files >= 1);
  const int ratio = h.levels[0].ratio_to_next;
  for (int l = 0; l + 1 < h.num_levels(); ++l)
    if (h.levels[static_cast<std::size_t>(l)].ratio_to_next != ratio)
      throw DataError(base.string() + ": an Enzo output has one RefineBy; " + h.name +
                      " has ratios " + std::to_string(ratio) + " and " +
                      std::to_string(h.levels[static_cast<std::size_t>(l)].ratio_to_next));
  const amr::Box& d0 = h.levels[0].domain;
  if (d0.lo != amr::IntVect{0, 0, 0})
    throw DataError(base.string() + ": an Enzo top grid starts at index 0; " + h.name +
                    " has level 0's domain " + d0.str());
  fs::create_directories(dir);

  // The tree: level 0's grids chained, then each grid's children chained under it.
  std::vector<EnzoNode> nodes;
  std::vector<std::vector<int>> node_of(static_cast<std::size_t>(h.num_levels()));
  for (int l = 0; l < h.num_levels(); ++l) {
    const auto& grids = h.levels[static_cast<std::size_t>(l)].grids;
    const std::vector<int> parent = l > 0 ? enzo_parents(h, l) : std::vector<int>();
    std::vector<int> last_child;
    if (l > 0) last_child.assign(h.levels[static_cast<std::size_t>(l - 1)].grids.size(), -1);
    int last_top = -1;
    for (int i = 0; i < static_cast<int>(grids.size()); ++i) {
      const int n = static_cast<int>(nodes.size());
      nodes.push_back({{l, i}});
      node_of[static_cast<std::size_t>(l)].push_back(n);
      if (l == 0) {
        if (last_top >= 0) nodes[static_cast<std::size_t>(last_top)].next_sibling = n;
        last_top = n;
        continue;
      }
      const auto p = static_cast<std::size_t>(parent[static_cast<std::size_t>(i)]);
      if (last_child[p] < 0)
        nodes[static_cast<std::size_t>(node_of[static_cast<std::size_t>(l - 1)][p])].first_child =
            n;
      else
        nodes[static_cast<std::size_t>(last_child[p])].next_sibling = n;
      last_child[p] = n;
    }
  }

  std::vector<std::unique_ptr<hdf5::Writer>> cpu;
  std::vector<std::string> cpu_names;
  for (int c = 0; c < cpu_files; ++c) {
    std::array<char, 16> suffix{};
    (void)std::snprintf(suffix.data(), suffix.size(), ".cpu%04d", c);
    cpu_names.push_back(name + suffix.data());
    cpu.push_back(std::make_unique<hdf5::Writer>(dir / cpu_names.back()));
  }

  std::ofstream hier(base.string() + ".hierarchy");
  if (!hier) throw DataError(base.string() + ".hierarchy: cannot open for writing");
  constexpr int kGhosts = 3; // GridDimension counts them, as Enzo's does; the data does not
  // Enzo's recursion (a grid, its level's chain, then its children) without the call stack: a
  // level's chain may be thousands long.
  struct EnzoFrame {
    int node, id, stage;
  };
  std::vector<EnzoFrame> stack{{0, 0, 0}};
  int next_id = 0;
  while (!stack.empty()) {
    EnzoFrame& f = stack.back();
    const EnzoNode& n = nodes[static_cast<std::size_t>(f.node)];
    if (f.stage == 0) {
      f.id = ++next_id;
      const int id = f.id;
      const amr::Box& b = h.grid(n.grid).box;
      const auto [lo, hi] = h.world_bounds(n.grid.level, b);
      const std::array<std::int64_t, 3> active{b.length(0), b.length(1), b.length(2)};
      const int c = (id - 1) % cpu_files;
      hier
          << "\nGrid = " << id << "\nTask              = " << c
          << "\nGridRank          = 3\nGridDimension     = "
          << enzo_ints3({active[0] + 2 * kGhosts, active[1] + 2 * kGhosts, active[2] + 2 * kGhosts})
          << "\nGridStartIndex    = " << enzo_ints3({kGhosts, kGhosts, kGhosts})
          << "\nGridEndIndex      = "
          << enzo_ints3({kGhosts + active[0] - 1, kGhosts + active[1] - 1, kGhosts + active[2] - 1})
          << "\nGridLeftEdge      = " << enzo_reals3(lo)
          << "\nGridRightEdge     = " << enzo_reals3(hi)
          << "\nTime              = " << format_real(h.time)
          << "\nNumberOfBaryonFields = " << h.fields.size()
          << "\nBaryonFileName = " << cpu_names[static_cast<std::size_t>(c)]
          << "\nNumberOfParticles   = 0\nPointer: Grid[" << id
          << "]->NextGridThisLevel = " << (n.next_sibling >= 0 ? id + 1 : 0) << "\n";
      std::array<char, 16> group{};
      (void)std::snprintf(group.data(), group.size(), "Grid%08d", id);
      hdf5::Writer& w = *cpu[static_cast<std::size_t>(c)];
      w.group(group.data());
      for (std::size_t k = 0; k < h.fields.size(); ++k)
        w.reals(std::string(group.data()) + "/" + h.fields[k],
                h.source()->read(n.grid, static_cast<int>(k)), float32,
                {active[2], active[1], active[0]});
      f.stage = 1;
      if (n.next_sibling >= 0) stack.push_back({n.next_sibling, 0, 0});
    } else if (f.stage == 1) {
      hier << "Pointer: Grid[" << f.id
           << "]->NextGridNextLevel = " << (n.first_child >= 0 ? next_id + 1 : 0) << "\n";
      f.stage = 2;
      if (n.first_child >= 0) stack.push_back({n.first_child, 0, 0});
    } else {
      stack.pop_back();
    }
  }
  if (!hier.flush()) throw DataError(base.string() + ".hierarchy: cannot write");

  std::ofstream p(base);
  if (!p) throw DataError(base.string() + ": cannot open for writing");
  const amr::IntVect top = d0.size();
  // Besides what amrvr reads, the keys yt's enzo frontend needs to load the output.
  p << "InitialTime         = " << format_real(h.time) << "\nInitialCycleNumber  = 0"
    << "\nCurrentTimeIdentifier = 0\nTopGridRank         = 3\nTopGridDimensions   = "
    << enzo_ints3({top[0], top[1], top[2]}) << "\nDomainLeftEdge      = " << enzo_reals3(h.prob_lo)
    << "\nDomainRightEdge     = " << enzo_reals3(h.prob_hi)
    << "\nLeftFaceBoundaryCondition  = 3 3 3\nRightFaceBoundaryCondition = 3 3 3"
    << "\nRefineBy            = " << (ratio > 0 ? ratio : 2)
    << "\nMaximumRefinementLevel = " << h.finest_level()
    << "\nVersionNumber       = 2.0\nHydroMethod         = 0\nDualEnergyFormalism = 0"
    << "\nMultiSpecies        = 0\nNumberOfParticles   = 0\nGamma               = 1.6667"
    << "\nComovingCoordinates = 0\nWriteGhostZones     = 0\nNumberOfGhostZones  = " << kGhosts
    << "\nCompilerPrecision   = " << (float32 ? "r4" : "r8") << "\n";
  for (std::size_t k = 0; k < h.fields.size(); ++k)
    p << "DataLabel[" << k << "]        = " << h.fields[k] << "\n";
  if (!p.flush()) throw DataError(base.string() + ": cannot write");
}

} // namespace amrvr::io
