// Grid values -> 3D image texels (see volume.hpp).
#include "vk/volume.hpp"

#include "core/half.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace amrvr::vk {

::vk::Format volume_format(VolumePrecision p) {
  return p == VolumePrecision::Float16 ? ::vk::Format::eR16Sfloat : ::vk::Format::eR32Sfloat;
}

std::uint32_t volume_texel_bytes(VolumePrecision p) {
  return p == VolumePrecision::Float16 ? 2 : 4;
}

std::vector<std::byte> volume_texels(const amr::Box& grid, std::span<const double> values,
                                     const amr::Box& piece, VolumePrecision p) {
  if (static_cast<std::int64_t>(values.size()) != grid.num_cells())
    throw std::runtime_error("volume_texels: " + std::to_string(values.size()) +
                             " values for grid " + grid.str() + " of " +
                             std::to_string(grid.num_cells()) + " cells");
  AMRVR_ASSERT(grid.contains(piece) && !piece.empty());
  const std::uint32_t tb = volume_texel_bytes(p);
  const double limit = p == VolumePrecision::Float16 ? 65504.0 : static_cast<double>(FLT_MAX);
  std::vector<std::byte> out(static_cast<std::size_t>(piece.num_cells()) * tb);
  std::byte* dst = out.data();
  for (int z = piece.lo[2]; z <= piece.hi[2]; ++z)
    for (int y = piece.lo[1]; y <= piece.hi[1]; ++y) {
      const double* row = values.data() + grid.offset({piece.lo[0], y, z});
      for (int i = 0; i < piece.length(0); ++i) {
        // Finite values beyond the format's range are clamped to its largest finite value (never
        // a silent Inf; GridResidency counts them for a warning); NaN and Inf stay what they are.
        double v = row[i];
        if (std::isfinite(v)) v = std::clamp(v, -limit, limit);
        const float f = static_cast<float>(v);
        if (p == VolumePrecision::Float16) {
          const std::uint16_t h = float_to_half(f);
          std::memcpy(dst, &h, 2);
        } else {
          std::memcpy(dst, &f, 4);
        }
        dst += tb;
      }
    }
  return out;
}

std::uint32_t volume_image_extent(std::uint32_t data, const DeviceInfo& device) {
  const bool power_of_two = data != 0 && (data & (data - 1)) == 0;
  return device.pads_power_of_two_extents && power_of_two ? data + 1 : data;
}

Image3D upload_volume(Context& ctx, StagingUploader& uploader, const amr::Box& grid,
                      std::span<const double> values, const amr::Box& piece, VolumePrecision p,
                      const std::string& name) {
  const auto size = piece.size();
  const ::vk::Extent3D data{static_cast<std::uint32_t>(size[0]),
                            static_cast<std::uint32_t>(size[1]),
                            static_cast<std::uint32_t>(size[2])};
  const DeviceInfo& dev = ctx.device();
  Image3D img(ctx, Image3DDesc{.width = volume_image_extent(data.width, dev),
                               .height = volume_image_extent(data.height, dev),
                               .depth = volume_image_extent(data.depth, dev),
                               .format = volume_format(p),
                               .usage = ::vk::ImageUsageFlagBits::eSampled |
                                        ::vk::ImageUsageFlagBits::eTransferDst |
                                        ::vk::ImageUsageFlagBits::eTransferSrc,
                               .name = name});
  const auto texels = volume_texels(grid, values, piece, p);
  uploader.upload(img, texels, data);
  return img;
}

} // namespace amrvr::vk
