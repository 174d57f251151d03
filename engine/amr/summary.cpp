#include "amr/summary.hpp"
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12 reports a false -Wrestrict inside std::string operator+ (GCC bug 105329).
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

#include "amr/box_index.hpp"
#include "core/error.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace amrvr::amr {

std::vector<std::int64_t> covered_cells_per_level(const Hierarchy& h) {
  std::vector<std::int64_t> out(h.levels.size(), 0);
  for (int l = 0; l + 1 < h.num_levels(); ++l) {
    const Level& coarse = h.levels[static_cast<std::size_t>(l)];
    const Level& fine = h.levels[static_cast<std::size_t>(l) + 1];
    const int r = coarse.ratio_to_next;
    if (r < 1) continue;
    // Fine boxes are aligned to the ratio and disjoint (validated), so their coarsened boxes are
    // disjoint too and covered_cells counts each covered coarse cell once.
    std::vector<Box> coarsened;
    coarsened.reserve(fine.grids.size());
    for (const auto& g : fine.grids)
      coarsened.push_back(g.box.coarsen(r));
    const BoxIndex index(coarsened);
    std::int64_t n = 0;
    for (const auto& g : coarse.grids)
      n += index.covered_cells(g.box);
    out[static_cast<std::size_t>(l)] = n;
  }
  return out;
}

Summary summarize(const Hierarchy& h, bool scan) {
  Summary s;
  s.name = h.name;
  s.time = h.time;
  s.kind = h.kind;
  s.prob_lo = h.prob_lo;
  s.prob_hi = h.prob_hi;
  const auto covered = covered_cells_per_level(h);
  for (int l = 0; l < h.num_levels(); ++l) {
    const Level& lev = h.levels[static_cast<std::size_t>(l)];
    LevelSummary ls;
    ls.level = l;
    ls.domain = lev.domain;
    ls.ratio_to_next = lev.ratio_to_next;
    ls.cell_size = h.cell_size(l);
    ls.num_grids = static_cast<std::int64_t>(lev.grids.size());
    ls.num_cells = lev.num_cells();
    ls.num_cells_covered = covered[static_cast<std::size_t>(l)];
    s.num_grids += ls.num_grids;
    s.num_cells += ls.num_cells;
    s.num_cells_covered += ls.num_cells_covered;
    s.levels.push_back(ls);
  }
  s.data_bytes = s.num_cells * static_cast<std::int64_t>(h.fields.size()) * 8;
  for (std::size_t c = 0; c < h.fields.size(); ++c) {
    FieldSummary f;
    f.name = h.fields[c];
    bool complete = h.num_grids() > 0;
    FieldRange r{INFINITY, -INFINITY};
    for (const auto& lev : h.levels)
      for (const auto& g : lev.grids) {
        if (g.ranges.size() <= c) {
          complete = false;
          continue;
        }
        // NaN bounds (a grid of NaNs) do not widen the range.
        if (g.ranges[c].min < r.min) r.min = g.ranges[c].min;
        if (g.ranges[c].max > r.max) r.max = g.ranges[c].max;
      }
    if (complete && r.min <= r.max) f.range = r;
    s.fields.push_back(std::move(f));
  }
  if (!scan) return s;
  if (!h.source()) throw DataError(h.name + ": no cell data to scan");
  s.scanned = true;
  for (std::size_t c = 0; c < h.fields.size(); ++c) {
    FieldScan fs;
    FieldRange r{INFINITY, -INFINITY};
    for (int l = 0; l < h.num_levels(); ++l)
      for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size()); ++g)
        for (double v : h.source()->read({l, g}, static_cast<int>(c))) {
          if (std::isnan(v)) {
            ++fs.nan_count;
          } else if (std::isinf(v)) {
            ++fs.inf_count;
          } else {
            r.min = std::min(r.min, v);
            r.max = std::max(r.max, v);
          }
        }
    if (r.min <= r.max) fs.range = r;
    s.fields[c].scan = fs;
  }
  return s;
}

namespace {

nlohmann::json vec(const Vec3d& v) {
  return nlohmann::json::array({v[0], v[1], v[2]});
}
nlohmann::json ivec(const IntVect& v) {
  return nlohmann::json::array({v[0], v[1], v[2]});
}
nlohmann::json opt(const std::optional<FieldRange>& r, bool max) {
  if (!r) return nullptr;
  return max ? r->max : r->min;
}

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string group(std::int64_t n) {
  std::string s = std::to_string(n);
  for (int i = static_cast<int>(s.size()) - 3; i > (n < 0 ? 1 : 0); i -= 3)
    s.insert(static_cast<std::size_t>(i), ",");
  return s;
}

} // namespace

nlohmann::json to_json(const Summary& s) {
  nlohmann::json j;
  j["format_version"] = 1;
  j["name"] = s.name;
  j["time"] = s.time;
  j["kind"] = to_string(s.kind);
  j["prob_lo"] = vec(s.prob_lo);
  j["prob_hi"] = vec(s.prob_hi);
  j["num_levels"] = s.levels.size();
  j["num_grids"] = s.num_grids;
  j["num_cells"] = s.num_cells;
  j["num_cells_covered"] = s.num_cells_covered;
  j["data_bytes"] = s.data_bytes;
  j["levels"] = nlohmann::json::array();
  for (const auto& l : s.levels)
    j["levels"].push_back({{"level", l.level},
                           {"domain", {{"lo", ivec(l.domain.lo)}, {"hi", ivec(l.domain.hi)}}},
                           {"ratio_to_next", l.ratio_to_next},
                           {"cell_size", vec(l.cell_size)},
                           {"num_grids", l.num_grids},
                           {"num_cells", l.num_cells},
                           {"num_cells_covered", l.num_cells_covered}});
  j["fields"] = nlohmann::json::array();
  for (const auto& f : s.fields) {
    nlohmann::json fj{{"name", f.name}, {"min", opt(f.range, false)}, {"max", opt(f.range, true)}};
    if (f.scan)
      fj["scan"] = {{"min", opt(f.scan->range, false)},
                    {"max", opt(f.scan->range, true)},
                    {"nan_count", f.scan->nan_count},
                    {"inf_count", f.scan->inf_count}};
    j["fields"].push_back(std::move(fj));
  }
  j["scanned"] = s.scanned;
  return j;
}

std::string to_text(const Summary& s) {
  std::ostringstream o;
  o << s.name << "\n";
  o << "  time " << num(s.time) << ", domain (" << num(s.prob_lo[0]) << ", " << num(s.prob_lo[1])
    << ", " << num(s.prob_lo[2]) << ") .. (" << num(s.prob_hi[0]) << ", " << num(s.prob_hi[1])
    << ", " << num(s.prob_hi[2]) << ")\n";
  o << "  " << s.levels.size() << " levels, " << group(s.num_grids) << " grids, "
    << group(s.num_cells) << " cells (" << group(s.num_cells_covered)
    << " covered by finer levels), " << group(s.data_bytes) << " bytes as float64\n";
  o << "  hierarchy: " << to_string(s.kind)
    << (s.kind == HierarchyKind::Nested ? " (each level nests in the one below)\n"
                                        : " (only leaves hold data; the finest level wins)\n");
  o << "  level  ratio  domain                              cell size                        "
       "grids        cells      covered\n";
  for (const auto& l : s.levels) {
    char line[512];
    const std::string dom = l.domain.str();
    const std::string dx =
        num(l.cell_size[0]) + " " + num(l.cell_size[1]) + " " + num(l.cell_size[2]);
    std::snprintf(line, sizeof line, "  %5d  %5s  %-34s  %-30s  %7s  %11s  %11s\n", l.level,
                  l.ratio_to_next ? std::to_string(l.ratio_to_next).c_str() : "-", dom.c_str(),
                  dx.c_str(), group(l.num_grids).c_str(), group(l.num_cells).c_str(),
                  group(l.num_cells_covered).c_str());
    o << line;
  }
  o << "  fields:\n";
  for (const auto& f : s.fields) {
    o << "    " << f.name << ": ";
    o << (f.range ? "range " + num(f.range->min) + " .. " + num(f.range->max) +
                        " (from per-grid min/max tables)"
                  : std::string("range unknown (no min/max tables)"));
    if (f.scan) {
      o << "; scan: "
        << (f.scan->range ? num(f.scan->range->min) + " .. " + num(f.scan->range->max)
                          : std::string("no finite values"))
        << ", " << f.scan->nan_count << " NaN, " << f.scan->inf_count << " Inf";
    }
    o << "\n";
  }
  return o.str();
}

} // namespace amrvr::amr
