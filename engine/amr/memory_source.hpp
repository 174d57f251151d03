#pragma once
// Cell data held in memory: what generators produce and tests build by hand.
#include "amr/hierarchy.hpp"

#include <functional>
#include <vector>

namespace amrvr::amr {

class MemorySource final : public GridSource {
public:
  // data[level][grid][component] holds box.num_cells() values, x fastest.
  using Data = std::vector<std::vector<std::vector<std::vector<double>>>>;
  explicit MemorySource(Data data) : data_(std::move(data)) {}
  [[nodiscard]] std::vector<double> read(GridRef grid, int component) const override;
  [[nodiscard]] const Data& data() const { return data_; }

private:
  Data data_;
};

// Fills every grid of `h` by evaluating f(component, world cell center) and attaches the result
// as h's source; grid value ranges are set from the values.
using CellFunction = std::function<double(int component, const Vec3d& center)>;
void fill_from_function(Hierarchy& h, const CellFunction& f);

} // namespace amrvr::amr
