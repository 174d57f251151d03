#include "io/plotfile.hpp"

#include "amr/validate.hpp"
#include "core/error.hpp"
#include "io/fab.hpp"
#include "io/plotfile_cell_h.hpp"
#include "io/plotfile_header.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace fs = std::filesystem;

namespace amrvr::io {
namespace {

amr::Box grow(const amr::Box& b, const amr::IntVect& n) {
  return {{b.lo[0] - n[0], b.lo[1] - n[1], b.lo[2] - n[2]},
          {b.hi[0] + n[0], b.hi[1] + n[1], b.hi[2] + n[2]}};
}

struct LevelFiles {
  fs::path folder;         // dir/Level_N
  std::string folder_name; // "Level_N", for messages
  std::vector<CellHeader::FabOnDisk> fabs;
  std::vector<amr::Box> boxes;
  amr::IntVect ngrow{0, 0, 0};
  int ncomp = 0;
  std::optional<RealFormat> real_format; // no per-FAB headers when set
};

class PlotfileSource final : public amr::GridSource {
public:
  PlotfileSource(fs::path dir, std::vector<LevelFiles> levels)
      : dir_(std::move(dir)), levels_(std::move(levels)) {}

  [[nodiscard]] std::vector<double> read(amr::GridRef g, int component) const override {
    AMRVR_ASSERT(g.level >= 0 && static_cast<std::size_t>(g.level) < levels_.size());
    const LevelFiles& lev = levels_[static_cast<std::size_t>(g.level)];
    AMRVR_ASSERT(g.index >= 0 && static_cast<std::size_t>(g.index) < lev.fabs.size());
    AMRVR_ASSERT(component >= 0 && component < lev.ncomp);
    const auto& fod = lev.fabs[static_cast<std::size_t>(g.index)];
    const amr::Box& valid = lev.boxes[static_cast<std::size_t>(g.index)];
    const fs::path path = lev.folder / fod.file;
    const std::string name = (dir_ / lev.folder_name / fod.file).string() + " offset " +
                             std::to_string(fod.offset) + " (level " + std::to_string(g.level) +
                             " grid " + std::to_string(g.index) + ")";
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) throw DataError(path.string() + ": cannot read (" + ec.message() + ")");
    std::ifstream f(path, std::ios::binary);
    if (!f) throw DataError(path.string() + ": cannot open for reading");
    if (fod.offset > size)
      throw DataError(name + ": offset lies beyond the end of the file (" + std::to_string(size) +
                      " bytes)");

    const amr::Box fab_box = grow(valid, lev.ngrow);
    FabHeader fh;
    if (lev.real_format) {
      fh.format = *lev.real_format;
      fh.box = fab_box;
      fh.ncomp = lev.ncomp;
    } else {
      std::string head(static_cast<std::size_t>(std::min<std::uintmax_t>(1024, size - fod.offset)),
                       '\0');
      f.seekg(static_cast<std::streamoff>(fod.offset));
      f.read(head.data(), static_cast<std::streamsize>(head.size()));
      head.resize(static_cast<std::size_t>(f.gcount()));
      fh = parse_fab_header(head, name);
      if (!(fh.box == fab_box))
        throw DataError(name + ": field FAB box (expected " + fab_box.str() + " from " +
                        lev.folder_name + "/Cell_H" +
                        (lev.ngrow == amr::IntVect{0, 0, 0} ? "" : " grown by the ghost width") +
                        ", got " + fh.box.str() + ")");
      if (fh.ncomp != lev.ncomp)
        throw DataError(name + ": field FAB component count (expected " +
                        std::to_string(lev.ncomp) + " from " + lev.folder_name + "/Cell_H, got " +
                        std::to_string(fh.ncomp) + ")");
    }
    const std::uint64_t need = fh.header_bytes + fh.data_bytes();
    if (size - fod.offset < need)
      throw DataError(name + ": FAB is shorter than its header says (expected " +
                      std::to_string(need) + " bytes from the offset, got " +
                      std::to_string(size - fod.offset) + ")");
    const auto cells = static_cast<std::size_t>(fab_box.num_cells());
    const std::size_t bytes = cells * static_cast<std::size_t>(fh.format.bytes());
    std::string raw(bytes, '\0');
    f.seekg(static_cast<std::streamoff>(fod.offset + fh.header_bytes +
                                        static_cast<std::uint64_t>(component) * bytes));
    f.read(raw.data(), static_cast<std::streamsize>(bytes));
    if (static_cast<std::size_t>(f.gcount()) != bytes)
      throw DataError(name + ": read of component " + std::to_string(component) +
                      " failed (expected " + std::to_string(bytes) + " bytes, got " +
                      std::to_string(f.gcount()) + ")");
    std::vector<double> all(cells);
    decode_reals(raw.data(), cells, fh.format, all.data());
    if (fab_box == valid) return all;
    std::vector<double> out;
    out.reserve(static_cast<std::size_t>(valid.num_cells()));
    for (int k = valid.lo[2]; k <= valid.hi[2]; ++k)
      for (int j = valid.lo[1]; j <= valid.hi[1]; ++j) {
        const auto row = static_cast<std::size_t>(fab_box.offset({valid.lo[0], j, k}));
        out.insert(out.end(), all.begin() + static_cast<std::ptrdiff_t>(row),
                   all.begin() + static_cast<std::ptrdiff_t>(row) + valid.length(0));
      }
    return out;
  }

private:
  fs::path dir_;
  std::vector<LevelFiles> levels_;
};

} // namespace

amr::Hierarchy read_plotfile(const fs::path& dir) {
  const std::string dname = dir.string();
  std::error_code ec;
  const auto st = fs::status(dir, ec);
  if (!fs::exists(st)) throw DataError(dname + ": no such plotfile directory");
  if (!fs::is_directory(st))
    throw DataError(dname + ": not a directory (a plotfile is a directory holding a Header file)");
  const fs::path header_path = dir / "Header";
  const PlotfileHeader ph =
      parse_plotfile_header(read_text_file(header_path), header_path.string());

  amr::Hierarchy h;
  h.name = dname;
  h.fields = ph.fields;
  h.time = ph.time;
  h.prob_lo = ph.prob_lo;
  h.prob_hi = ph.prob_hi;
  const int ncomp = static_cast<int>(ph.fields.size());
  std::vector<LevelFiles> files;
  for (std::size_t l = 0; l < ph.levels.size(); ++l) {
    const auto& e = ph.levels[l];
    amr::Level lev;
    lev.domain = ph.domains[l];
    lev.ratio_to_next = l < ph.ratios.size() ? ph.ratios[l] : 0;

    const fs::path cell_h = dir / (e.cell_path + "_H");
    const std::string cname = cell_h.string();
    const CellHeader ch = parse_cell_header(read_text_file(cell_h), cname);
    if (ch.ncomp != ncomp)
      throw DataError(cname + ": field component count (expected " + std::to_string(ncomp) +
                      ", the variable count in " + header_path.string() + ", got " +
                      std::to_string(ch.ncomp) + ")");
    if (ch.boxes.size() != e.grid_bounds.size())
      throw DataError(cname + ": field box count (expected " +
                      std::to_string(e.grid_bounds.size()) + ", the grid count of level " +
                      std::to_string(l) + " in " + header_path.string() + " line " +
                      std::to_string(e.line) + ", got " + std::to_string(ch.boxes.size()) + ")");
    LevelFiles lf;
    lf.folder = cell_h.parent_path();
    lf.folder_name = fs::path(e.cell_path).parent_path().string();
    lf.fabs = ch.fabs;
    lf.boxes = ch.boxes;
    lf.ngrow = ch.ngrow;
    lf.ncomp = ch.ncomp;
    lf.real_format = ch.real_format;
    // Data files are opened only when a grid is read, but a missing one is a structural
    // error worth reporting at load time; there are only a handful per level.
    std::map<std::string, bool> seen;
    for (const auto& f : ch.fabs) {
      if (!seen.emplace(f.file, true).second) continue;
      const fs::path p = lf.folder / f.file;
      const auto fst = fs::status(p, ec);
      if (!fs::exists(fst))
        throw DataError(p.string() + ": file not found (named by " + cname + ")");
      if (!fs::is_regular_file(fst))
        throw DataError(p.string() + ": not a regular file (named by " + cname + ")");
    }
    lev.grids.resize(ch.boxes.size());
    for (std::size_t g = 0; g < ch.boxes.size(); ++g) {
      lev.grids[g].box = ch.boxes[g];
      if (!ch.min.empty()) {
        lev.grids[g].ranges.resize(static_cast<std::size_t>(ncomp));
        for (std::size_t c = 0; c < static_cast<std::size_t>(ncomp); ++c)
          lev.grids[g].ranges[c] = {ch.min[g][c], ch.max[g][c]};
      }
    }
    h.levels.push_back(std::move(lev));
    files.push_back(std::move(lf));
  }
  amr::validate(h);
  h.set_source(std::make_shared<PlotfileSource>(dir, std::move(files)));
  return h;
}

void write_plotfile(const amr::Hierarchy& h, const fs::path& dir,
                    const PlotfileWriteOptions& options) {
  write_plotfile(h, dir, options, PlotfileGhostOptions{});
}

void write_plotfile(const amr::Hierarchy& h, const fs::path& dir,
                    const PlotfileWriteOptions& options, const PlotfileGhostOptions& ghosts) {
  if (options.cell_h_version != 1 && options.cell_h_version != 3)
    throw DataError("write_plotfile: cell_h_version must be 1 or 3, got " +
                    std::to_string(options.cell_h_version));
  if (options.grids_per_data_file < 1)
    throw DataError("write_plotfile: grids_per_data_file must be >= 1");
  if (!h.source()) throw DataError("write_plotfile: " + h.name + " has no cell data");
  const RealFormat format{options.real_type, options.byte_order};
  const auto ncomp = static_cast<int>(h.fields.size());
  fs::create_directories(dir);

  PlotfileHeader ph;
  ph.fields = h.fields;
  ph.time = h.time;
  ph.prob_lo = h.prob_lo;
  ph.prob_hi = h.prob_hi;
  for (int l = 0; l < h.num_levels(); ++l) {
    const amr::Level& lev = h.levels[static_cast<std::size_t>(l)];
    if (l < h.finest_level()) ph.ratios.push_back(lev.ratio_to_next);
    ph.domains.push_back(lev.domain);
    ph.steps.push_back(0);
    ph.dx.push_back(h.cell_size(l));
    PlotfileHeader::LevelEntry e;
    e.level = l;
    e.time = h.time;
    e.cell_path = "Level_" + std::to_string(l) + "/Cell";
    for (const auto& g : lev.grids)
      e.grid_bounds.push_back(h.world_bounds(l, g.box));
    ph.levels.push_back(std::move(e));

    const fs::path folder = dir / ("Level_" + std::to_string(l));
    fs::create_directories(folder);
    CellHeader ch;
    ch.version = options.cell_h_version;
    ch.ncomp = ncomp;
    ch.ngrow = ghosts.ngrow;
    ch.ngrow_as_vector = ghosts.ngrow_as_vector || ghosts.ngrow[0] != ghosts.ngrow[1] ||
                         ghosts.ngrow[0] != ghosts.ngrow[2];
    if (options.cell_h_version == 3) ch.real_format = format;
    std::string blob;
    int file_index = -1;
    auto flush = [&] {
      if (file_index < 0) return;
      char name[32];
      std::snprintf(name, sizeof name, "Cell_D_%05d", file_index);
      std::ofstream f(folder / name, std::ios::binary | std::ios::trunc);
      f.write(blob.data(), static_cast<std::streamsize>(blob.size()));
      if (!f) throw std::runtime_error((folder / name).string() + ": write failed");
      blob.clear();
    };
    for (std::size_t g = 0; g < lev.grids.size(); ++g) {
      if (g % static_cast<std::size_t>(options.grids_per_data_file) == 0) {
        flush();
        ++file_index;
      }
      const amr::Box& valid = lev.grids[g].box;
      const amr::Box fab_box = grow(valid, ghosts.ngrow);
      char name[32];
      std::snprintf(name, sizeof name, "Cell_D_%05d", file_index);
      ch.fabs.push_back({name, blob.size()});
      ch.boxes.push_back(valid);
      if (options.cell_h_version == 1) blob += format_fab_header(format, fab_box, ncomp);
      std::vector<double> mins, maxs;
      for (int c = 0; c < ncomp; ++c) {
        const std::vector<double> v = h.source()->read({l, static_cast<int>(g)}, c);
        AMRVR_ASSERT(static_cast<std::int64_t>(v.size()) == valid.num_cells());
        double mn = std::nan(""), mx = std::nan("");
        for (double x : v) {
          const double s = stored_value(x, format);
          if (std::isnan(s)) continue;
          if (std::isnan(mn) || s < mn) mn = s;
          if (std::isnan(mx) || s > mx) mx = s;
        }
        mins.push_back(mn);
        maxs.push_back(mx);
        if (fab_box == valid) {
          encode_reals(v, format, blob);
          continue;
        }
        std::vector<double> all(static_cast<std::size_t>(fab_box.num_cells()), ghosts.ghost_value);
        std::size_t i = 0;
        for (int k = valid.lo[2]; k <= valid.hi[2]; ++k)
          for (int j = valid.lo[1]; j <= valid.hi[1]; ++j)
            for (int x = valid.lo[0]; x <= valid.hi[0]; ++x)
              all[static_cast<std::size_t>(fab_box.offset({x, j, k}))] = v[i++];
        encode_reals(all, format, blob);
      }
      ch.min.push_back(std::move(mins));
      ch.max.push_back(std::move(maxs));
    }
    flush();
    std::ofstream f(folder / "Cell_H", std::ios::binary | std::ios::trunc);
    f << format_cell_header(ch);
    if (!f) throw std::runtime_error((folder / "Cell_H").string() + ": write failed");
  }
  std::ofstream f(dir / "Header", std::ios::binary | std::ios::trunc);
  f << format_plotfile_header(ph);
  if (!f) throw std::runtime_error((dir / "Header").string() + ": write failed");
}

} // namespace amrvr::io
