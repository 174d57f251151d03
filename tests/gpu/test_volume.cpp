// Grid data as 3D images: sub-allocated, uploaded through the staging ring (in slabs, across
// flushes), proven by a compute shader that texelFetches every voxel, and read back directly.
#include "gpu_fixture.hpp"
#include "gpu_helpers.hpp"

#include "core/half.hpp"
#include "vk/compute.hpp"
#include "vk/resources.hpp"
#include "vk/volume.hpp"

#include <cmath>
#include <cstring>
#include <vector>

using amrvr::amr::Box;
using amrvr::test::GpuFixture;
namespace avk = amrvr::vk;

namespace {

std::vector<double> grid_values(const Box& b) {
  std::vector<double> v(static_cast<std::size_t>(b.num_cells()));
  for (int z = b.lo[2]; z <= b.hi[2]; ++z)
    for (int y = b.lo[1]; y <= b.hi[1]; ++y)
      for (int x = b.lo[0]; x <= b.hi[0]; ++x)
        v[static_cast<std::size_t>(b.offset({x, y, z}))] =
            std::sin(0.37 * x) * std::cos(0.21 * y) + 0.01 * z + 1e-3 * x * y;
  return v;
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture,
                  "gpu: grid values in an R32_SFLOAT 3D image, texelFetch at every voxel") {
  const Box grid{{-4, 10, 3}, {32, 32, 21}}; // 37 x 23 x 19, odd sizes on purpose
  const auto values = grid_values(grid);
  // A ring of 16 KiB holds 4 of the 3404-byte z slices: the upload takes 5 slabs and 5 submits.
  avk::StagingUploader up(ctx(), 16 * 1024);
  avk::Image3D img = avk::upload_volume(ctx(), up, grid, values, grid,
                                        avk::VolumePrecision::Float32, "grid 0 level 0");
  up.flush();
  CHECK(up.submits() == 5);
  CHECK(up.bytes_uploaded() == 37U * 23U * 19U * 4U);

  const auto got = amrvr::test::sample_all(ctx(), img, grid);
  int wrong = 0;
  for (std::size_t i = 0; i < values.size(); ++i)
    wrong += got[i] != static_cast<float>(values[i]);
  CHECK(wrong == 0);

  // The image itself, copied back, holds the uploaded bytes.
  const auto bytes = avk::read_image(ctx(), img);
  const auto texels = avk::volume_texels(grid, values, grid, avk::VolumePrecision::Float32);
  CHECK(bytes == texels);
  CHECK(img.layout == ::vk::ImageLayout::eShaderReadOnlyOptimal);
}

TEST_CASE_FIXTURE(GpuFixture, "gpu: half-precision R16_SFLOAT image of a grid piece") {
  const Box grid{{0, 0, 0}, {40, 17, 12}};
  const Box piece{{5, 3, 2}, {30, 17, 9}}; // a sub-box, as split_box produces
  const auto values = grid_values(grid);
  avk::StagingUploader up(ctx());
  avk::Image3D img = avk::upload_volume(ctx(), up, grid, values, piece,
                                        avk::VolumePrecision::Float16, "half piece");
  up.flush();
  CHECK(img.desc().format == ::vk::Format::eR16Sfloat);
  const auto got = amrvr::test::sample_all(ctx(), img, piece);
  int wrong = 0;
  double max_rel = 0.0;
  std::size_t i = 0;
  for (int z = piece.lo[2]; z <= piece.hi[2]; ++z)
    for (int y = piece.lo[1]; y <= piece.hi[1]; ++y)
      for (int x = piece.lo[0]; x <= piece.hi[0]; ++x, ++i) {
        const double v = values[static_cast<std::size_t>(grid.offset({x, y, z}))];
        const float expected = amrvr::half_to_float(amrvr::float_to_half(static_cast<float>(v)));
        wrong += got[i] != expected;
        if (std::abs(v) > 1e-2)
          max_rel = std::max(max_rel, std::abs(static_cast<double>(got[i]) - v) / std::abs(v));
      }
  CHECK(i == static_cast<std::size_t>(piece.num_cells()));
  CHECK(wrong == 0);
  CHECK(max_rel <= 1.0 / 2048.0); // half keeps 11 significant bits
}

TEST_CASE_FIXTURE(
    GpuFixture,
    "gpu: power-of-two grid extents are padded where the driver keys variants on them") {
  // llvmpipe compiles a fragment shader variant per combination of its images' power-of-two
  // flags; padded, every grid image is non-power-of-two and one variant serves all draws.
  const Box grid{{0, 0, 0}, {15, 7, 11}}; // 16 x 8 x 12
  const auto values = grid_values(grid);
  avk::StagingUploader up(ctx());
  avk::Image3D img =
      avk::upload_volume(ctx(), up, grid, values, grid, avk::VolumePrecision::Float32, "pot grid");
  up.flush();
  const auto& dev = ctx().device();
  const auto e = img.extent();
  CHECK(dev.pads_power_of_two_extents == (dev.driver_name.find("llvmpipe") != std::string::npos));
  CHECK(e.width == (dev.pads_power_of_two_extents ? 17U : 16U));
  CHECK(e.height == (dev.pads_power_of_two_extents ? 9U : 8U));
  CHECK(e.depth == 12U);
  CHECK(avk::volume_image_extent(1, dev) == (dev.pads_power_of_two_extents ? 2U : 1U));
  CHECK(avk::volume_image_extent(12, dev) == 12U);
  const auto got = amrvr::test::sample_all(ctx(), img, grid);
  int wrong = 0;
  for (std::size_t i = 0; i < values.size(); ++i)
    wrong += got[i] != static_cast<float>(values[i]);
  CHECK(wrong == 0);
}

TEST_CASE_FIXTURE(GpuFixture,
                  "gpu: hundreds of grid images share a few memory blocks and one submit") {
  constexpr int n_grids = 300;
  const Box grid{{0, 0, 0}, {7, 9, 5}};
  const auto values = grid_values(grid);
  const auto before = ctx().memory_stats();
  {
    std::vector<avk::Image3D> images;
    avk::StagingUploader up(ctx());
    for (int g = 0; g < n_grids; ++g)
      images.push_back(avk::upload_volume(ctx(), up, grid, values, grid,
                                          avk::VolumePrecision::Float32,
                                          "grid " + std::to_string(g)));
    up.flush();
    CHECK(up.submits() == 1);
    CHECK(up.copies() == n_grids);
    const auto s = ctx().memory_stats();
    CHECK(s.allocations == before.allocations + n_grids + 1); // + the staging ring
    CHECK(s.blocks <= before.blocks + 2);                     // one for images, one for staging
    CHECK(s.bytes_allocated >= before.bytes_allocated + n_grids * grid.num_cells() * 4);
    // Spot-check one image in the middle of the batch.
    const auto got = amrvr::test::sample_all(ctx(), images[n_grids / 2], grid);
    int wrong = 0;
    for (std::size_t i = 0; i < values.size(); ++i)
      wrong += got[i] != static_cast<float>(values[i]);
    CHECK(wrong == 0);
  }
  const auto after = ctx().memory_stats();
  CHECK(after.allocations == before.allocations);
  CHECK(after.bytes_allocated == before.bytes_allocated);
}

TEST_CASE_FIXTURE(GpuFixture,
                  "gpu: images beyond maxImageDimension3D are refused with the numbers") {
  const auto max_dim = ctx().device().max_image_dimension_3d;
  try {
    avk::Image3D img(
        ctx(), avk::Image3DDesc{.width = max_dim + 1, .height = 1, .depth = 1, .name = "too long"});
    FAIL("expected an error");
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    CHECK(what.find("maxImageDimension3D " + std::to_string(max_dim)) != std::string::npos);
    CHECK(what.find("too long") != std::string::npos);
  }
}
