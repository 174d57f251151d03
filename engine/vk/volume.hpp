#pragma once
// Grid data as 3D images: one R32_SFLOAT (or R16_SFLOAT for half precision) image per grid piece,
// sub-allocated from the context's blocks and filled through a StagingUploader, so thousands of
// grids go up in a handful of submits.
#include "amr/box.hpp"
#include "vk/resources.hpp"

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace amrvr::vk {

enum class VolumePrecision { Float32, Float16 };

[[nodiscard]] ::vk::Format volume_format(VolumePrecision p);
[[nodiscard]] std::uint32_t volume_texel_bytes(VolumePrecision p);

// Texels of `piece` (a box inside `grid`) taken from `values` (the whole grid's cells, x fastest,
// grid.num_cells() entries), converted to the image format. Finite values beyond the format's
// range are clamped to its largest finite value (±65504 for float16), never turned into Inf.
[[nodiscard]] std::vector<std::byte> volume_texels(const amr::Box& grid,
                                                   std::span<const double> values,
                                                   const amr::Box& piece, VolumePrecision p);

// The image extent that holds `data` texels along one axis on `device`: `data`, or data + 1 where
// the device keys shader variants on power-of-two extents and `data` is one (see
// DeviceInfo::pads_power_of_two_extents). The extra texels are never written nor read.
[[nodiscard]] std::uint32_t volume_image_extent(std::uint32_t data, const DeviceInfo& device);

// A sampled, transfer-destination 3D image holding `piece` at its origin (volume_image_extent),
// uploaded (recorded into `uploader`; usable once it is flushed).
[[nodiscard]] Image3D upload_volume(Context& ctx, StagingUploader& uploader, const amr::Box& grid,
                                    std::span<const double> values, const amr::Box& piece,
                                    VolumePrecision p, const std::string& name);

} // namespace amrvr::vk
