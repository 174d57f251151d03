#include "io/enzo/enzo_hierarchy.hpp"

#include "core/error.hpp"
#include "io/plotfile_header.hpp"
#include "io/text_reader.hpp"

#include <charconv>
#include <cmath>
#include <optional>

namespace amrvr::io {
namespace {
// A named scope inside the anonymous one: unity builds put other readers' helpers (is_blank,
// trim, ...) in the same translation unit.
namespace enzo_text {

bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front()))
    s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back()))
    s.remove_suffix(1);
  return s;
}

// One `Key = value` line of either file; `object` names it in messages.
struct Entry {
  std::string_view key;
  std::string_view value;
  int line = 0;
};

// What a message names, built only when one is thrown: a hierarchy has millions of lines.
struct Object {
  Object(const char* n) : name(n) {}
  Object(std::string_view n) : name(n) {}
  Object(const std::string& n) : name(n) {}
  Object(std::string_view n, int g, std::string_view k = {}, bool p = false)
      : name(n), grid(g), key(k), pointer(p) {}
  std::string_view name; // "Grid", a parameter's key, "Pointer: Grid["
  int grid = 0;          // > 0: a grid's number after the name
  std::string_view key;  // after the number: "GridLeftEdge", "]->NextGridThisLevel"
  bool pointer = false;  // "Pointer: Grid[3]->NextGridThisLevel", without blanks
  [[nodiscard]] std::string str() const {
    std::string s(name);
    if (grid > 0) s += (pointer ? "" : " ") + std::to_string(grid);
    if (!key.empty()) s += (pointer ? "" : " ") + std::string(key);
    return s;
  }
};

class Parser {
public:
  Parser(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}

  // The next non-blank line, trimmed, with `#` comments removed when `comments`; false at the end.
  bool next_line(std::string_view& out, bool comments) {
    while (pos_ < text_.size()) {
      const std::size_t end = std::min(text_.find('\n', pos_), text_.size());
      std::string_view l = text_.substr(pos_, end - pos_);
      pos_ = end + 1;
      ++line_;
      if (comments) l = l.substr(0, std::min(l.find('#'), l.size()));
      l = trim(l);
      if (!l.empty()) {
        out = l;
        return true;
      }
    }
    return false;
  }
  [[nodiscard]] int line() const { return line_; }
  [[nodiscard]] const std::string& file() const { return file_; }

  [[noreturn]] void fail(const Object& object, int line, const std::string& expected,
                         const std::string& got) const {
    throw DataError(file_ + ": " + object.str() +
                    (line > 0 ? " (line " + std::to_string(line) + ")" : "") + ": expected " +
                    expected + ", got " + got);
  }

private:
  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  int line_ = 0;
};

std::optional<Entry> split_entry(std::string_view l, int line) {
  const std::size_t eq = l.find('=');
  if (eq == std::string_view::npos) return std::nullopt;
  return Entry{trim(l.substr(0, eq)), trim(l.substr(eq + 1)), line};
}

// The value's blank-separated tokens, exactly N of them.
template <std::size_t N>
std::array<std::string_view, N> tokens(const Parser& p, const Object& object, const Entry& e) {
  std::array<std::string_view, N> out{};
  std::string_view rest = e.value;
  for (std::size_t i = 0; i < N; ++i) {
    rest = trim(rest);
    std::size_t end = 0;
    while (end < rest.size() && !is_blank(rest[end]))
      ++end;
    if (end == 0)
      p.fail(object, e.line, std::to_string(N) + (N == 1 ? " value" : " values"),
             quote_for_message(e.value, 60));
    out[i] = rest.substr(0, end);
    rest.remove_prefix(end);
  }
  if (!trim(rest).empty())
    p.fail(object, e.line, std::to_string(N) + (N == 1 ? " value" : " values"),
           quote_for_message(e.value, 60));
  return out;
}

std::int64_t to_int(const Parser& p, const Object& object, const Entry& e, std::string_view t,
                    std::int64_t min, std::int64_t max) {
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc{} || end != t.data() + t.size())
    p.fail(object, e.line, "an integer", quote_for_message(t));
  if (v < min || v > max)
    p.fail(object, e.line, "an integer in " + std::to_string(min) + ".." + std::to_string(max),
           std::to_string(v));
  return v;
}

double to_real(const Parser& p, const Object& object, const Entry& e, std::string_view t) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc{} || end != t.data() + t.size() || !std::isfinite(v))
    p.fail(object, e.line, "a finite number", quote_for_message(t));
  return v;
}

template <std::size_t N>
std::array<std::int64_t, N> ints(const Parser& p, const Object& object, const Entry& e,
                                 std::int64_t min, std::int64_t max) {
  const auto t = tokens<N>(p, object, e);
  std::array<std::int64_t, N> v{};
  for (std::size_t i = 0; i < N; ++i)
    v[i] = to_int(p, object, e, t[i], min, max);
  return v;
}

amr::Vec3d reals3(const Parser& p, const Object& object, const Entry& e) {
  const auto t = tokens<3>(p, object, e);
  return {to_real(p, object, e, t[0]), to_real(p, object, e, t[1]), to_real(p, object, e, t[2])};
}

std::string join3(const std::array<std::int64_t, 3>& v) {
  return std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]);
}

// Keys a grid block must have, in the bit order of EnzoGridKeys::seen.
constexpr std::array<const char*, 9> kGridKeys{
    "GridRank",      "GridDimension", "GridStartIndex",       "GridEndIndex",  "GridLeftEdge",
    "GridRightEdge", "Time",          "NumberOfBaryonFields", "BaryonFileName"};

int grid_key_index(std::string_view key) {
  for (std::size_t i = 0; i < kGridKeys.size(); ++i)
    if (key == kGridKeys[i]) return static_cast<int>(i);
  return -1;
}

constexpr std::int64_t kMaxGridCells = std::int64_t{1} << 31;

void finish_grid(const Parser& p, const EnzoGrid& g, unsigned seen) {
  const Object object{"Grid", g.id};
  for (std::size_t i = 0; i < kGridKeys.size(); ++i) {
    const bool needed = i != 6 /* Time */ && (i != 8 || g.num_baryon_fields > 0);
    if (needed && (seen & (1u << i)) == 0)
      p.fail(object, g.line, std::string("a '") + kGridKeys[i] + " = ...' line in its block",
             "none");
  }
  std::int64_t cells = 1;
  for (std::size_t d = 0; d < 3; ++d) {
    if (g.start_index[d] >= g.dimension[d] || g.end_index[d] < g.start_index[d] ||
        g.end_index[d] >= g.dimension[d])
      p.fail({"Grid", g.id, "GridStartIndex/GridEndIndex"}, g.line,
             "0 <= start <= end < GridDimension (" + join3(g.dimension) + ")",
             join3(g.start_index) + " .. " + join3(g.end_index));
    if (!(g.right_edge[static_cast<int>(d)] > g.left_edge[static_cast<int>(d)]))
      p.fail({"Grid", g.id, "GridLeftEdge/GridRightEdge"}, g.line, "left < right on every axis",
             format_real(g.left_edge[static_cast<int>(d)]) + " .. " +
                 format_real(g.right_edge[static_cast<int>(d)]) + " on axis " + std::to_string(d));
    cells *= g.dimension[d];
  }
  if (cells > kMaxGridCells)
    p.fail({"Grid", g.id, "GridDimension"}, g.line, "at most 2^31 cells a grid",
           join3(g.dimension));
}

struct PointerLine {
  int this_level = 0; // lines, 0: not given
  int next_level = 0;
};

// "Pointer: Grid[i]->NextGridThisLevel = j" (or NextGridNextLevel).
void parse_pointer(const Parser& p, std::string_view l, int line, std::vector<EnzoGrid>& grids,
                   std::vector<PointerLine>& lines) {
  const Object object = "Pointer line";
  const std::string form = "'Pointer: Grid[i]->NextGridThisLevel = j' or NextGridNextLevel";
  std::string_view rest = trim(l.substr(8)); // after "Pointer:"
  if (rest.substr(0, 5) != "Grid[") p.fail(object, line, form, quote_for_message(l, 60));
  rest.remove_prefix(5);
  const std::size_t close = rest.find(']');
  if (close == std::string_view::npos) p.fail(object, line, form, quote_for_message(l, 60));
  const Entry whole{{}, l, line};
  const auto from = to_int(p, "Pointer line Grid[i]", whole, rest.substr(0, close), 1,
                           static_cast<std::int64_t>(grids.size()));
  rest.remove_prefix(close + 1);
  const auto e = split_entry(rest, line);
  if (!e || (e->key != "->NextGridThisLevel" && e->key != "->NextGridNextLevel"))
    p.fail(object, line, form, quote_for_message(l, 60));
  const bool next_level = e->key == "->NextGridNextLevel";
  const Object what{"Pointer: Grid[", static_cast<int>(from),
                    next_level ? "]->NextGridNextLevel" : "]->NextGridThisLevel", true};
  const auto to = ints<1>(p, what, *e, 0, kEnzoMaxGrids)[0];
  EnzoGrid& g = grids[static_cast<std::size_t>(from - 1)];
  PointerLine& pl = lines[static_cast<std::size_t>(from - 1)];
  int& seen = next_level ? pl.next_level : pl.this_level;
  if (seen != 0)
    p.fail(what, line, "one such line",
           "a second (the first on line " + std::to_string(seen) + ")");
  seen = line;
  (next_level ? g.next_next_level : g.next_this_level) = static_cast<int>(to);
}

// Levels and parents from the pointers, without recursion (a level's sibling chain may be
// millions long).
void walk_tree(const Parser& p, std::vector<EnzoGrid>& grids,
               const std::vector<PointerLine>& lines) {
  const auto n = static_cast<std::int64_t>(grids.size());
  struct Visit {
    int id, level, parent, from; // from: the grid whose pointer leads here (0 for grid 1)
    bool next_level;
  };
  std::vector<char> reached(grids.size(), 0);
  std::vector<Visit> stack{{1, 0, 0, 0, false}};
  while (!stack.empty()) {
    const Visit v = stack.back();
    stack.pop_back();
    const Object pointer{"Pointer: Grid[", v.from,
                         v.next_level ? "]->NextGridNextLevel" : "]->NextGridThisLevel", true};
    const int pointer_line =
        v.from == 0 ? 0
                    : (v.next_level ? lines[static_cast<std::size_t>(v.from - 1)].next_level
                                    : lines[static_cast<std::size_t>(v.from - 1)].this_level);
    if (v.id < 1 || v.id > n)
      p.fail(pointer, pointer_line, "0 (none) or a grid 1.." + std::to_string(n) + " of the file",
             std::to_string(v.id));
    EnzoGrid& g = grids[static_cast<std::size_t>(v.id - 1)];
    if (reached[static_cast<std::size_t>(v.id - 1)] != 0)
      p.fail(pointer, pointer_line,
             "a grid no other pointer leads to (each grid has one place in the tree)",
             "Grid " + std::to_string(v.id) + ", reached before (a cycle or a shared grid)");
    if (v.level >= kEnzoMaxLevels)
      p.fail(pointer, pointer_line, "at most " + std::to_string(kEnzoMaxLevels) + " levels",
             "Grid " + std::to_string(v.id) + " on level " + std::to_string(v.level));
    reached[static_cast<std::size_t>(v.id - 1)] = 1;
    g.level = v.level;
    g.parent = v.parent;
    // Popped sibling first, as Enzo writes the grids: a grid reached twice is blamed on the
    // later pointer in the file.
    if (g.next_next_level != 0) stack.push_back({g.next_next_level, v.level + 1, v.id, v.id, true});
    if (g.next_this_level != 0)
      stack.push_back({g.next_this_level, v.level, v.parent, v.id, false});
  }
  for (std::size_t i = 0; i < grids.size(); ++i)
    if (reached[i] == 0)
      p.fail({"Grid", static_cast<int>(i) + 1}, grids[i].line,
             "a place in the tree (a pointer from Grid 1 or its descendants leading to it)",
             "no pointer to it");
}

EnzoParameters parse_parameters(std::string_view text, const std::string& file) {
  Parser p(text, file);
  EnzoParameters out;
  std::optional<Entry> rank, dims, left, right, refine, time;
  std::vector<std::optional<std::string>> labels;
  std::string_view l;
  bool first = true;
  while (p.next_line(l, true)) {
    if (first && l == "Internal:")
      p.fail("first line", p.line(), "an Enzo 2 parameter file of 'Key = value' lines",
             "Enzo 3's libconfig format (not supported)");
    first = false;
    const auto e = split_entry(l, p.line());
    if (!e) continue; // not a parameter amrvr reads
    auto keep = [&](std::optional<Entry>& slot) {
      if (slot)
        p.fail(std::string(e->key), e->line, "one such line",
               "a second (the first on line " + std::to_string(slot->line) + ")");
      slot = *e;
    };
    if (e->key == "TopGridRank")
      keep(rank);
    else if (e->key == "TopGridDimensions")
      keep(dims);
    else if (e->key == "DomainLeftEdge")
      keep(left);
    else if (e->key == "DomainRightEdge")
      keep(right);
    else if (e->key == "RefineBy")
      keep(refine);
    else if (e->key == "InitialTime")
      keep(time);
    else if (e->key.substr(0, 10) == "DataLabel[" && e->key.back() == ']') {
      const std::string object(e->key);
      const auto i =
          to_int(p, object, *e, e->key.substr(10, e->key.size() - 11), 0, kEnzoMaxFields - 1);
      if (static_cast<std::size_t>(i) >= labels.size())
        labels.resize(static_cast<std::size_t>(i) + 1);
      auto& slot = labels[static_cast<std::size_t>(i)];
      if (slot) p.fail(object, e->line, "one such line", "a second");
      const std::string name(e->value);
      // The name is an HDF5 dataset name and is printed and matched by --field.
      for (const char c : name)
        if (c < 0x21 || c > 0x7e || c == '/')
          p.fail(object, e->line, "a field name of printable ASCII without blanks or '/'",
                 quote_for_message(name, 60));
      if (name.empty()) p.fail(object, e->line, "a field name", "an empty value");
      slot = name;
    }
  }
  auto need = [&](const std::optional<Entry>& slot, const char* key, const char* form) {
    if (!slot) p.fail(key, 0, std::string("a line '") + key + " = " + form + "'", "none");
    return *slot;
  };
  const Entry r = need(rank, "TopGridRank", "3");
  const auto rank_value = ints<1>(p, "TopGridRank", r, INT64_MIN, INT64_MAX)[0];
  if (rank_value != 3)
    p.fail("TopGridRank", r.line, "3 (1D and 2D data are not supported)",
           std::to_string(rank_value));
  out.top_grid_dimensions = ints<3>(p, "TopGridDimensions",
                                    need(dims, "TopGridDimensions", "nx ny nz"), 1, kEnzoMaxCells);
  const Entry le = need(left, "DomainLeftEdge", "x y z");
  const Entry re = need(right, "DomainRightEdge", "x y z");
  out.domain_left = reals3(p, "DomainLeftEdge", le);
  out.domain_right = reals3(p, "DomainRightEdge", re);
  for (int d = 0; d < 3; ++d)
    if (!(out.domain_right[d] > out.domain_left[d]))
      p.fail("DomainRightEdge", re.line, "more than DomainLeftEdge on every axis",
             format_real(out.domain_right[d]) + " <= " + format_real(out.domain_left[d]) +
                 " on axis " + std::to_string(d));
  out.refine_by =
      static_cast<int>(ints<1>(p, "RefineBy", need(refine, "RefineBy", "2"), 2, 1024)[0]);
  const Entry t = need(time, "InitialTime", "t");
  out.time = to_real(p, "InitialTime", t, tokens<1>(p, "InitialTime", t)[0]);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (!labels[i])
      p.fail("DataLabel[" + std::to_string(i) + "]", 0,
             "a line for every field up to DataLabel[" + std::to_string(labels.size() - 1) + "]",
             "none");
    out.fields.push_back(*labels[i]);
  }
  return out;
}

std::vector<EnzoGrid> parse_hierarchy(std::string_view text, const std::string& file) {
  Parser p(text, file);
  std::vector<EnzoGrid> grids;
  std::vector<PointerLine> pointer_lines;
  unsigned seen = 0;
  std::string_view l;
  while (p.next_line(l, false)) {
    const int line = p.line();
    if (l.substr(0, 8) == "Pointer:") {
      if (grids.empty()) p.fail("first grid", line, "'Grid = 1'", quote_for_message(l, 60));
      parse_pointer(p, l, line, grids, pointer_lines);
      continue;
    }
    const auto e = split_entry(l, line);
    if (!e) p.fail("line", line, "'Key = value' or a Pointer line", quote_for_message(l, 60));
    if (e->key == "Grid") {
      const auto next = static_cast<std::int64_t>(grids.size()) + 1;
      if (next > kEnzoMaxGrids)
        p.fail("Grid", line, "at most " + std::to_string(kEnzoMaxGrids) + " grids", "more");
      const auto id = ints<1>(p, "Grid", *e, INT64_MIN, INT64_MAX)[0];
      if (id != next)
        p.fail("Grid", line,
               "Grid = " + std::to_string(next) + " (grids are numbered from 1 in file order)",
               "Grid = " + std::to_string(id));
      if (!grids.empty()) finish_grid(p, grids.back(), seen);
      seen = 0;
      EnzoGrid g;
      g.id = static_cast<int>(id);
      g.line = line;
      grids.push_back(std::move(g));
      pointer_lines.emplace_back();
      continue;
    }
    if (grids.empty()) p.fail("first grid", line, "'Grid = 1'", quote_for_message(l, 60));
    const int k = grid_key_index(e->key);
    if (k < 0) continue; // Task, FieldType, NumberOfParticles, ...: not needed here
    EnzoGrid& g = grids.back();
    const Object object{"Grid", g.id, e->key};
    if ((seen & (1u << k)) != 0)
      p.fail(object, line, "one such line in the grid's block", "a second");
    seen |= 1u << k;
    switch (k) {
    case 0: {
      const auto rank = ints<1>(p, object, *e, INT64_MIN, INT64_MAX)[0];
      if (rank != 3)
        p.fail(object, line, "3 (1D and 2D data are not supported)", std::to_string(rank));
      break;
    }
    case 1:
      g.dimension = ints<3>(p, object, *e, 1, kEnzoMaxCells);
      break;
    case 2:
      g.start_index = ints<3>(p, object, *e, 0, kEnzoMaxCells);
      break;
    case 3:
      g.end_index = ints<3>(p, object, *e, 0, kEnzoMaxCells);
      break;
    case 4:
      g.left_edge = reals3(p, object, *e);
      break;
    case 5:
      g.right_edge = reals3(p, object, *e);
      break;
    case 6:
      g.time = to_real(p, object, *e, tokens<1>(p, object, *e)[0]);
      break;
    case 7:
      g.num_baryon_fields = static_cast<int>(ints<1>(p, object, *e, 0, kEnzoMaxFields)[0]);
      break;
    default:
      if (e->value.empty()) p.fail(object, line, "a file name", "an empty value");
      g.baryon_file = std::string(e->value);
      break;
    }
  }
  if (grids.empty()) p.fail("first grid", 0, "'Grid = 1'", "no grid (an empty hierarchy)");
  finish_grid(p, grids.back(), seen);
  walk_tree(p, grids, pointer_lines);
  return grids;
}

amr::Box grid_box(const EnzoParameters& p, const EnzoGrid& g, const std::string& file) {
  const Object object{"Grid", g.id};
  amr::Box domain;
  try {
    domain = enzo_level_domain(p, g.level);
  } catch (const DataError& e) {
    throw DataError(file + ": " + object.str() + " (line " + std::to_string(g.line) + ") on " +
                    e.what());
  }
  const auto active = g.active_cells();
  amr::Box b;
  for (int d = 0; d < 3; ++d) {
    const double width = p.domain_right[d] - p.domain_left[d];
    const double n = domain.hi[d] + 1.0;
    // Edges in cells of the grid's level; Enzo prints them to ~16 digits.
    const double lo = (g.left_edge[d] - p.domain_left[d]) / width * n;
    const double hi = (g.right_edge[d] - p.domain_left[d]) / width * n;
    const double lo_r = std::round(lo), hi_r = std::round(hi);
    const char* axis = d == 0 ? "x" : d == 1 ? "y" : "z";
    auto fail = [&](const std::string& what, const std::string& expected, const std::string& got) {
      throw DataError(file + ": " + object.str() + " " + what + " (line " + std::to_string(g.line) +
                      "): expected " + expected + ", got " + got);
    };
    if (!(lo_r >= 0.0 && lo_r <= n && hi_r >= 0.0 && hi_r <= n))
      fail(std::string("GridLeftEdge/GridRightEdge ") + axis,
           "edges inside the domain " + format_real(p.domain_left[d]) + " .. " +
               format_real(p.domain_right[d]),
           format_real(g.left_edge[d]) + " .. " + format_real(g.right_edge[d]));
    if (std::abs(lo - lo_r) > 1e-6 || std::abs(hi - hi_r) > 1e-6)
      fail(std::string("GridLeftEdge/GridRightEdge ") + axis,
           "edges on level " + std::to_string(g.level) + "'s cell lattice (cell size " +
               format_real(width / n) + " from DomainLeftEdge)",
           format_real(lo) + " .. " + format_real(hi) + " cells");
    if (static_cast<std::int64_t>(hi_r - lo_r) != active[static_cast<std::size_t>(d)])
      fail(std::string("GridRightEdge ") + axis,
           "GridLeftEdge + " + std::to_string(active[static_cast<std::size_t>(d)]) +
               " active cells (GridEndIndex - GridStartIndex + 1) = " +
               format_real(g.left_edge[d] +
                           static_cast<double>(active[static_cast<std::size_t>(d)]) * width / n),
           format_real(g.right_edge[d]));
    b.lo[d] = static_cast<int>(lo_r);
    b.hi[d] = static_cast<int>(hi_r) - 1;
  }
  return b;
}

} // namespace enzo_text
} // namespace

std::array<std::int64_t, 3> EnzoGrid::active_cells() const {
  return {end_index[0] - start_index[0] + 1, end_index[1] - start_index[1] + 1,
          end_index[2] - start_index[2] + 1};
}

amr::Box enzo_level_domain(const EnzoParameters& p, int level) {
  amr::Box b;
  for (int d = 0; d < 3; ++d) {
    std::int64_t n = p.top_grid_dimensions[static_cast<std::size_t>(d)];
    for (int l = 0; l < level && n <= kEnzoMaxCells; ++l)
      n *= p.refine_by;
    if (n > kEnzoMaxCells)
      throw DataError("level " + std::to_string(level) + ": expected at most 2^30 cells per axis " +
                      "(TopGridDimensions × RefineBy^level), got more");
    b.lo[d] = 0;
    b.hi[d] = static_cast<int>(n - 1);
  }
  return b;
}

EnzoParameters parse_enzo_parameters(std::string_view text, const std::string& file) {
  return enzo_text::parse_parameters(text, file);
}

std::vector<EnzoGrid> parse_enzo_hierarchy(std::string_view text, const std::string& file) {
  return enzo_text::parse_hierarchy(text, file);
}

amr::Box enzo_grid_box(const EnzoParameters& p, const EnzoGrid& g, const std::string& file) {
  return enzo_text::grid_box(p, g, file);
}

} // namespace amrvr::io
