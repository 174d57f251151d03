#include "io/image.hpp"

#include "core/error.hpp"
#include "io/png_memory.hpp"

#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

namespace amrvr::io {

static_assert(std::endian::native == std::endian::little, "the .npy writer assumes little-endian");

// PNG files are the in-memory codec (png_memory.hpp) plus file I/O: one libpng setup for both.
void write_png(const std::filesystem::path& path, int width, int height,
               std::span<const std::uint8_t> rgba) {
  AMRVR_ASSERT(width > 0 && height > 0);
  AMRVR_ASSERT(rgba.size() ==
               static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
  std::string bytes;
  try {
    bytes = encode_png(width, height, 4, rgba);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": writing PNG failed: " + e.what());
  }
  std::ofstream out(path, std::ios::binary);
  if (!out)
    throw std::runtime_error(path.string() + ": cannot open for writing: " + std::strerror(errno));
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.flush();
  if (!out) throw std::runtime_error(path.string() + ": write error");
}

Rgba8Image read_png(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path.string() + ": cannot open PNG file");
  const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) throw DataError(path.string() + ": read error");
  return decode_png(bytes, path.string(), std::size_t{65536} * 65536);
}

void write_npy(const std::filesystem::path& path, std::span<const float> data,
               const std::vector<std::size_t>& shape) {
  std::size_t count = 1;
  std::string dims;
  for (std::size_t d : shape) {
    count *= d;
    dims += std::to_string(d) + ", ";
  }
  AMRVR_ASSERT(count == data.size());
  if (shape.size() > 1) dims.resize(dims.size() - 1); // "(3, 4, 2," → numpy wants "(3, 4, 2)"
  if (shape.size() > 1) dims.pop_back();
  if (shape.size() == 1) dims.pop_back(); // "(5,)"
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + dims + "), }";
  // Magic (6) + version (2) + length (2) + header + '\n' is a multiple of 64 (NEP 1).
  const std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
  const char magic[] = {'\x93', 'N', 'U', 'M', 'P', 'Y', 1, 0};
  out.write(magic, 8);
  const auto len = static_cast<std::uint16_t>(header.size());
  const char len_bytes[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
  out.write(len_bytes, 2);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(reinterpret_cast<const char*>(data.data()),
            static_cast<std::streamsize>(data.size() * sizeof(float)));
  if (!out) throw std::runtime_error(path.string() + ": write error");
}

NpyArray read_npy(const std::filesystem::path& path) {
  const std::string p = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(p + ": cannot open .npy file");
  char magic[8] = {};
  in.read(magic, 8);
  if (!in || std::memcmp(magic, "\x93NUMPY", 6) != 0)
    throw DataError(p + ": not a .npy file (bad magic)");
  const int major = magic[6];
  std::size_t header_len = 0;
  if (major == 1) {
    unsigned char b[2] = {};
    in.read(reinterpret_cast<char*>(b), 2);
    header_len = b[0] | (std::size_t{b[1]} << 8);
  } else if (major == 2 || major == 3) {
    unsigned char b[4] = {};
    in.read(reinterpret_cast<char*>(b), 4);
    header_len =
        b[0] | (std::size_t{b[1]} << 8) | (std::size_t{b[2]} << 16) | (std::size_t{b[3]} << 24);
  } else {
    throw DataError(p + ": unsupported .npy version " + std::to_string(major));
  }
  if (!in || header_len > (1u << 20)) throw DataError(p + ": truncated or oversized .npy header");
  std::string header(header_len, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header_len));
  if (!in) throw DataError(p + ": truncated .npy header");

  auto value_of = [&](const std::string& key) {
    const auto k = header.find("'" + key + "'");
    if (k == std::string::npos) throw DataError(p + ": .npy header has no '" + key + "'");
    const auto colon = header.find(':', k);
    if (colon == std::string::npos) throw DataError(p + ": malformed .npy header");
    return colon + 1;
  };
  const auto dpos = header.find('\'', value_of("descr"));
  const auto dend = header.find('\'', dpos + 1);
  if (dpos == std::string::npos || dend == std::string::npos)
    throw DataError(p + ": malformed descr");
  const std::string descr = header.substr(dpos + 1, dend - dpos - 1);
  if (descr != "<f4" && descr != "<f8")
    throw DataError(p + ": .npy dtype '" + descr + "' not supported (expected '<f4' or '<f8')");
  const auto fpos = value_of("fortran_order");
  if (header.compare(header.find_first_not_of(' ', fpos), 5, "False") != 0)
    throw DataError(p + ": Fortran-order .npy arrays are not supported");
  const auto s0 = header.find('(', value_of("shape"));
  const auto s1 = header.find(')', s0);
  if (s0 == std::string::npos || s1 == std::string::npos) throw DataError(p + ": malformed shape");
  NpyArray arr;
  std::size_t count = 1;
  std::string dims = header.substr(s0 + 1, s1 - s0 - 1);
  std::size_t pos = 0;
  while (pos < dims.size()) {
    const auto next = dims.find(',', pos);
    std::string tok = dims.substr(pos, next == std::string::npos ? std::string::npos : next - pos);
    pos = next == std::string::npos ? dims.size() : next + 1;
    if (tok.find_first_not_of(' ') == std::string::npos) continue;
    try {
      arr.shape.push_back(std::stoull(tok));
    } catch (const std::exception&) {
      throw DataError(p + ": bad shape entry '" + tok + "'");
    }
    // Checked before multiplying: a product that wraps around could pass the size check below.
    constexpr std::size_t kMaxCount = std::size_t{1} << 32;
    const std::size_t extent = arr.shape.back();
    if (extent != 0 && count > kMaxCount / extent)
      throw DataError(p + ": .npy array too large (shape entry " + tok +
                      " makes more than 2^32 values)");
    count *= extent;
  }
  arr.data.resize(count);
  if (descr == "<f4") {
    in.read(reinterpret_cast<char*>(arr.data.data()), static_cast<std::streamsize>(count * 4));
  } else {
    std::vector<double> tmp(count);
    in.read(reinterpret_cast<char*>(tmp.data()), static_cast<std::streamsize>(count * 8));
    for (std::size_t i = 0; i < count; ++i)
      arr.data[i] = static_cast<float>(tmp[i]);
  }
  if (!in)
    throw DataError(p + ": .npy data truncated: expected " + std::to_string(count) + " values");
  return arr;
}

} // namespace amrvr::io
