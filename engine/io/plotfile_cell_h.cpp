#include "io/plotfile_cell_h.hpp"
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12 reports a false -Wrestrict inside std::string's operator+ (GCC bug 105329).
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

#include "core/error.hpp"
#include "io/plotfile_header.hpp"
#include "io/text_reader.hpp"

namespace amrvr::io {
namespace {

// "N,M" then N rows of M "v," entries.
std::vector<std::vector<double>> parse_table(TextReader& in, const std::string& what,
                                             std::size_t rows, int cols) {
  const int line = in.line();
  const std::int64_t n = in.integer(what + " table row count", 0, INT64_MAX);
  in.expect(',', what + " table size");
  const std::int64_t m = in.integer(what + " table column count", 0, INT64_MAX);
  if (n != static_cast<std::int64_t>(rows) || m != cols)
    in.fail(what + " table size (line " + std::to_string(line) + ")",
            std::to_string(rows) + "," + std::to_string(cols) + " (boxes,components)",
            std::to_string(n) + "," + std::to_string(m));
  std::vector<std::vector<double>> t(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    t[i].reserve(static_cast<std::size_t>(cols));
    for (int j = 0; j < cols; ++j) {
      t[i].push_back(
          in.real(what + " of box " + std::to_string(i) + " component " + std::to_string(j)));
      in.expect(',', what + " table entry separator");
    }
  }
  return t;
}

std::string box_text(const amr::Box& b) {
  return "((" + std::to_string(b.lo[0]) + "," + std::to_string(b.lo[1]) + "," +
         std::to_string(b.lo[2]) + ") (" + std::to_string(b.hi[0]) + "," + std::to_string(b.hi[1]) +
         "," + std::to_string(b.hi[2]) + ") (0,0,0))";
}

} // namespace

CellHeader parse_cell_header(std::string_view text, const std::string& file) {
  TextReader in(text, file);
  CellHeader h;
  h.version = in.int_in("Cell_H version", 1, 4);
  h.how = in.int_in("how (0 or 1)", 0, 1);
  h.ncomp = in.int_in("component count", 1, kMaxFields);
  if (in.next_is('(')) {
    h.ngrow = in.int_vect("ghost width", 0, 64);
    h.ngrow_as_vector = true;
  } else {
    const int g = in.int_in("ghost width", 0, 64);
    h.ngrow = {g, g, g};
  }
  in.expect('(', "box array");
  const int box_line = in.line();
  const std::int64_t n = in.integer("box array size", 1, kMaxGridsPerLevel);
  (void)in.integer("box array hash", INT64_MIN, INT64_MAX);
  for (std::int64_t i = 0; i < n; ++i) {
    if (!in.next_is('('))
      in.fail("box " + std::to_string(i) + " (line " + std::to_string(box_line) + " declares " +
                  std::to_string(n) + " boxes, found " + std::to_string(i) + ")",
              "'(('", in.describe_next());
    const amr::Box b = in.box("box " + std::to_string(i), kMaxIndex);
    const std::int64_t cells = checked_num_cells(b);
    if (cells < 0 || cells > kMaxFabCells)
      in.fail("box " + std::to_string(i) + " " + b.str() + " has " +
              (cells < 0 ? "over 2^62" : std::to_string(cells)) + " cells, more than the limit " +
              std::to_string(kMaxFabCells));
    h.boxes.push_back(b);
  }
  if (!in.next_is(')'))
    in.fail("end of box array (line " + std::to_string(box_line) + " declares " +
                std::to_string(n) + " boxes)",
            "')'", in.describe_next());
  in.expect(')', "end of box array");
  const int fod_line = in.line();
  const std::int64_t nfod = in.integer("FabOnDisk count", 0, kMaxGridsPerLevel);
  if (nfod != n)
    in.fail(std::to_string(n) + " boxes declared, " + std::to_string(nfod) +
            " FabOnDisk entries (line " + std::to_string(fod_line) + ")");
  for (std::int64_t i = 0; i < n; ++i) {
    if (in.at_end())
      in.fail(std::to_string(n) + " boxes declared, " + std::to_string(i) + " FabOnDisk entries");
    const std::string key = in.word("FabOnDisk entry " + std::to_string(i));
    if (key != "FabOnDisk:")
      in.fail("FabOnDisk entry " + std::to_string(i) + " of " + std::to_string(n), "'FabOnDisk:'",
              quote_for_message(key));
    CellHeader::FabOnDisk f;
    f.file = in.word("FabOnDisk file name");
    if (f.file.find('/') != std::string::npos || f.file.find('\\') != std::string::npos ||
        f.file == "." || f.file == "..")
      in.fail("FabOnDisk file name", "a file name in the level folder", quote_for_message(f.file));
    f.offset = static_cast<std::uint64_t>(in.integer("FabOnDisk offset", 0, INT64_MAX));
    h.fabs.push_back(std::move(f));
  }
  const auto rows = static_cast<std::size_t>(n);
  if (h.version == 1 || h.version == 3) {
    h.min = parse_table(in, "minimum", rows, h.ncomp);
    h.max = parse_table(in, "maximum", rows, h.ncomp);
  }
  if (h.version == 4) {
    // Whole-MultiFab min and max per component: not per grid, so not kept.
    for (int pass = 0; pass < 2; ++pass)
      for (int j = 0; j < h.ncomp; ++j) {
        (void)in.real("MultiFab-wide range of component " + std::to_string(j));
        in.expect(',', "range separator");
      }
  }
  if (h.version >= 2) {
    if (in.at_end()) in.fail("real descriptor", "'((8, (64 11 52 ...' ", "end of file");
    h.real_format = parse_real_descriptor(in);
  }
  return h;
}

std::string format_cell_header(const CellHeader& h) {
  std::string s = std::to_string(h.version) + "\n" + std::to_string(h.how) + "\n" +
                  std::to_string(h.ncomp) + "\n";
  if (h.ngrow_as_vector)
    s += "(" + std::to_string(h.ngrow[0]) + "," + std::to_string(h.ngrow[1]) + "," +
         std::to_string(h.ngrow[2]) + ")\n";
  else
    s += std::to_string(h.ngrow[0]) + "\n";
  s += "(" + std::to_string(h.boxes.size()) + " 0\n";
  for (const auto& b : h.boxes)
    s += box_text(b) + "\n";
  s += ")\n" + std::to_string(h.fabs.size()) + "\n";
  for (const auto& f : h.fabs)
    s += "FabOnDisk: " + f.file + " " + std::to_string(f.offset) + "\n";
  s += "\n";
  if (h.version == 1 || h.version == 3) {
    for (const auto* t : {&h.min, &h.max}) {
      s += std::to_string(t->size()) + "," + std::to_string(h.ncomp) + "\n";
      for (const auto& row : *t) {
        for (double v : row)
          s += format_real(v) + ",";
        s += "\n";
      }
      s += "\n";
    }
  }
  if (h.real_format) s += format_real_descriptor(*h.real_format) + "\n";
  return s;
}

} // namespace amrvr::io
