#include "io/chombo/chombo_writer.hpp"

#include "core/error.hpp"
#include "io/hdf5/hdf5_file.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace amrvr::io {

void write_chombo(const amr::Hierarchy& h, const std::filesystem::path& path, bool float32) {
  for (int d = 0; d < 3; ++d)
    if (h.prob_lo[d] != 0.0)
      throw DataError(path.string() + ": a Chombo file's origin is 0; " + h.name + " has prob_lo " +
                      std::to_string(h.prob_lo[d]) + " on axis " + std::to_string(d));
  for (int l = 0; l < h.num_levels(); ++l) {
    const amr::Vec3d dx = h.cell_size(l);
    if (std::abs(dx[1] - dx[0]) > 1e-12 * dx[0] || std::abs(dx[2] - dx[0]) > 1e-12 * dx[0])
      throw DataError(path.string() + ": a Chombo level has one cell size; level " +
                      std::to_string(l) + " of " + h.name + " has anisotropic cells");
  }
  AMRVR_ASSERT(h.source() != nullptr);
  hdf5::Writer w(path);
  w.attribute("/", "num_levels", std::int64_t{h.num_levels()});
  w.attribute("/", "num_components", static_cast<std::int64_t>(h.fields.size()));
  for (std::size_t c = 0; c < h.fields.size(); ++c)
    w.attribute("/", "component_" + std::to_string(c), h.fields[c]);
  w.attribute("/", "time", h.time);
  w.group("Chombo_global");
  w.attribute("Chombo_global", "SpaceDim", std::int64_t{3});
  const std::vector<std::string> box_members{"lo_i", "lo_j", "lo_k", "hi_i", "hi_j", "hi_k"};
  for (int l = 0; l < h.num_levels(); ++l) {
    const amr::Level& level = h.levels[static_cast<std::size_t>(l)];
    const std::string g = "level_" + std::to_string(l);
    w.group(g);
    w.attribute(g, "dx", h.cell_size(l)[0]);
    w.attribute(g, "time", h.time);
    w.attribute(g, "ref_ratio", std::int64_t{level.ratio_to_next > 0 ? level.ratio_to_next : 1});
    const amr::Box& d = level.domain;
    w.attribute_ints(g, "prob_domain", box_members,
                     {d.lo[0], d.lo[1], d.lo[2], d.hi[0], d.hi[1], d.hi[2]});
    w.group(g + "/data_attributes");
    w.attribute_ints(g + "/data_attributes", "outputGhost", {"intvecti", "intvectj", "intvectk"},
                     {0, 0, 0});
    w.attribute(g + "/data_attributes", "comps", static_cast<std::int64_t>(h.fields.size()));
    std::vector<amr::Box> boxes;
    std::vector<std::int64_t> offsets{0};
    std::vector<double> data;
    for (int i = 0; i < static_cast<int>(level.grids.size()); ++i) {
      boxes.push_back(level.grids[static_cast<std::size_t>(i)].box);
      for (int c = 0; c < static_cast<int>(h.fields.size()); ++c) {
        const std::vector<double> v = h.source()->read({l, i}, c);
        data.insert(data.end(), v.begin(), v.end());
      }
      offsets.push_back(static_cast<std::int64_t>(data.size()));
    }
    w.boxes(g + "/boxes", boxes);
    w.reals(g + "/data:datatype=0", data, float32);
    w.ints(g + "/data:offsets=0", offsets);
  }
}

} // namespace amrvr::io
