#pragma once
// Image files: 8-bit RGBA PNG (libpng) and NumPy .npy float32 arrays (format version 1.0,
// little-endian '<f4', C order), so rendered images are compared as numbers. Row 0 of every
// image is its top row. Errors name the file.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace amrvr::io {

struct Rgba8Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba; // width·height·4, row-major, row 0 at the top
};

// Throws std::runtime_error (environment) when the file cannot be written.
void write_png(const std::filesystem::path& path, int width, int height,
               std::span<const std::uint8_t> rgba);
// Reads any PNG libpng understands, converted to 8-bit RGBA. DataError on a bad file.
[[nodiscard]] Rgba8Image read_png(const std::filesystem::path& path);

struct NpyArray {
  std::vector<std::size_t> shape;
  std::vector<float> data; // C order
};

// Writes `data` (product of `shape` values) as a float32 .npy file.
void write_npy(const std::filesystem::path& path, std::span<const float> data,
               const std::vector<std::size_t>& shape);
// Reads a float32 ('<f4') or float64 ('<f8', converted) C-order .npy file of format 1.x/2.x.
[[nodiscard]] NpyArray read_npy(const std::filesystem::path& path);

} // namespace amrvr::io
