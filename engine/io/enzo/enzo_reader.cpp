#include "io/enzo/enzo_reader.hpp"

#include "amr/validate.hpp"
#include "core/error.hpp"
#include "io/enzo/enzo_hierarchy.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/text_reader.hpp"

#include <array>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace amrvr::io {
namespace {

constexpr std::string_view kEnzoHierarchySuffix = ".hierarchy";

fs::path enzo_parameter_file_of(const fs::path& path) {
  const std::string s = path.string();
  if (s.size() > kEnzoHierarchySuffix.size() &&
      s.compare(s.size() - kEnzoHierarchySuffix.size(), kEnzoHierarchySuffix.size(),
                kEnzoHierarchySuffix) == 0)
    return s.substr(0, s.size() - kEnzoHierarchySuffix.size());
  return path;
}

struct EnzoGridData {
  int id = 0;   // Enzo's grid number: the dataset group /Grid%08i
  int file = 0; // index into EnzoSource::files_
  std::array<std::int64_t, 3> active{}, dimension{}, start{}; // x, y, z
};

class EnzoSource : public amr::GridSource {
public:
  EnzoSource(std::vector<fs::path> files, std::vector<std::string> fields,
             std::vector<std::vector<EnzoGridData>> grids)
      : paths_(std::move(files)), files_(paths_.size()), fields_(std::move(fields)),
        grids_(std::move(grids)) {}

  std::vector<double> read(amr::GridRef g, int component) const override {
    const EnzoGridData& gd =
        grids_.at(static_cast<std::size_t>(g.level)).at(static_cast<std::size_t>(g.index));
    const hdf5::File& f = file(gd.file);
    std::array<char, 32> group{};
    (void)std::snprintf(group.data(), group.size(), "/Grid%08d/", gd.id);
    const std::string dataset = group.data() + fields_.at(static_cast<std::size_t>(component));
    const std::vector<std::int64_t> shape = f.shape(dataset);
    const std::vector<std::int64_t> active{gd.active[2], gd.active[1], gd.active[0]};
    const std::vector<std::int64_t> with_ghosts{gd.dimension[2], gd.dimension[1], gd.dimension[0]};
    if (shape == active) return f.read_block(dataset, {0, 0, 0}, active);
    if (shape != with_ghosts) {
      auto text = [](const std::vector<std::int64_t>& v) {
        std::string s = "[";
        for (std::size_t i = 0; i < v.size(); ++i)
          s += (i > 0 ? ", " : "") + std::to_string(v[i]);
        return s + "]";
      };
      f.fail(dataset, "expected shape " + text(active) + " (the active cells, z slowest) or " +
                          text(with_ghosts) + " (GridDimension, with ghost zones), got " +
                          text(shape));
    }
    return f.read_block(dataset, {gd.start[2], gd.start[1], gd.start[0]}, active);
  }

private:
  // Opened on first use: an output may have thousands of .cpu files and a view reads few.
  const hdf5::File& file(int i) const {
    const std::lock_guard lock(mutex_);
    auto& slot = files_.at(static_cast<std::size_t>(i));
    if (!slot) slot = std::make_unique<const hdf5::File>(paths_[static_cast<std::size_t>(i)]);
    return *slot;
  }

  std::vector<fs::path> paths_;
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<const hdf5::File>> files_;
  std::vector<std::string> fields_;
  std::vector<std::vector<EnzoGridData>> grids_;
};

} // namespace

bool is_enzo_output(const fs::path& path) {
  std::error_code ec;
  const fs::path parameters = enzo_parameter_file_of(path);
  return fs::is_regular_file(parameters, ec) &&
         fs::is_regular_file(fs::path(parameters.string() + std::string(kEnzoHierarchySuffix)), ec);
}

amr::Hierarchy read_enzo(const fs::path& path) {
  const fs::path parameter_path = enzo_parameter_file_of(path);
  const fs::path hierarchy_path = parameter_path.string() + std::string(kEnzoHierarchySuffix);
  const EnzoParameters p =
      parse_enzo_parameters(read_text_file(parameter_path), parameter_path.string());
  const std::string hfile = hierarchy_path.string();
  const std::vector<EnzoGrid> grids = parse_enzo_hierarchy(read_text_file(hierarchy_path), hfile);
  if (p.fields.empty())
    throw DataError(parameter_path.string() +
                    ": DataLabel[0]: expected the name of at least one field, got none");

  amr::Hierarchy h;
  h.name = parameter_path.string();
  h.fields = p.fields;
  h.time = p.time;
  h.prob_lo = p.domain_left;
  h.prob_hi = p.domain_right;
  int levels = 0;
  for (const EnzoGrid& g : grids)
    levels = std::max(levels, g.level + 1);
  for (int l = 0; l < levels; ++l) {
    amr::Level level;
    level.domain = enzo_level_domain(p, l);
    level.ratio_to_next = l + 1 < levels ? p.refine_by : 0;
    h.levels.push_back(std::move(level));
  }

  const fs::path dir = parameter_path.parent_path();
  std::vector<fs::path> files;
  std::map<std::string, int> file_index;
  std::vector<std::vector<EnzoGridData>> data(static_cast<std::size_t>(levels));
  for (const EnzoGrid& g : grids) {
    const std::string object = "Grid " + std::to_string(g.id);
    const std::string at = " (line " + std::to_string(g.line) + ")";
    if (g.num_baryon_fields != static_cast<int>(p.fields.size()))
      throw DataError(hfile + ": " + object + " NumberOfBaryonFields" + at + ": expected " +
                      std::to_string(p.fields.size()) + " (the DataLabels of " +
                      parameter_path.string() + "), got " + std::to_string(g.num_baryon_fields));
    auto [it, added] = file_index.try_emplace(g.baryon_file, static_cast<int>(files.size()));
    if (added) {
      // Enzo writes the path it ran with ("./DD0010/data0010.cpu0000"); yt looks for the
      // basename beside the parameter file when that path does not exist.
      const fs::path named = dir / g.baryon_file;
      const fs::path beside = dir / fs::path(g.baryon_file).filename();
      std::error_code ec;
      if (fs::is_regular_file(named, ec))
        files.push_back(named);
      else if (fs::is_regular_file(beside, ec))
        files.push_back(beside);
      else
        throw DataError(hfile + ": " + object + " BaryonFileName" + at + ": expected a file, got " +
                        "none at " + named.string() +
                        (beside != named ? " or " + beside.string() : std::string()));
    }
    EnzoGridData gd;
    gd.id = g.id;
    gd.file = it->second;
    gd.active = g.active_cells();
    gd.dimension = g.dimension;
    gd.start = g.start_index;
    h.levels[static_cast<std::size_t>(g.level)].grids.push_back({enzo_grid_box(p, g, hfile), {}});
    data[static_cast<std::size_t>(g.level)].push_back(gd);
  }
  amr::validate(h);
  h.set_source(std::make_shared<EnzoSource>(std::move(files), p.fields, std::move(data)));
  return h;
}

} // namespace amrvr::io
