#include "io/fab.hpp"
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12 reports a false -Wrestrict inside std::string's operator+ (GCC bug 105329).
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

#include "core/error.hpp"

#include <array>
#include <bit>
#include <cstring>
#include <limits>

namespace amrvr::io {
namespace {

constexpr std::array<int, 8> kFormat64{64, 11, 52, 0, 1, 12, 0, 1023};
constexpr std::array<int, 8> kFormat32{32, 8, 23, 0, 1, 9, 0, 127};

// "(N, (a b c ...))": N is the real's size in bytes, the list is up to 16 integers.
std::vector<std::int64_t> parse_long_list(TextReader& in, const std::string& what, int& bytes) {
  in.expect('(', what);
  bytes = in.int_in(what + " byte count", 1, 16);
  in.expect(',', what);
  in.expect('(', what);
  std::vector<std::int64_t> v;
  while (!in.next_is(')')) {
    if (v.size() == 16) in.fail(what, "at most 16 entries", "more");
    v.push_back(in.integer(what + " entry", -100000, 100000));
  }
  in.expect(')', what);
  in.expect(')', what);
  return v;
}

template <std::size_t N>
bool equals(const std::vector<std::int64_t>& v, const std::array<int, N>& a) {
  if (v.size() != N) return false;
  for (std::size_t i = 0; i < N; ++i)
    if (v[i] != a[i]) return false;
  return true;
}

std::string list_str(const std::vector<std::int64_t>& v) {
  std::string s = "(";
  for (std::size_t i = 0; i < v.size(); ++i)
    s += (i ? " " : "") + std::to_string(v[i]);
  return s + ")";
}

} // namespace

RealFormat parse_real_descriptor(TextReader& in) {
  RealFormat f;
  in.expect('(', "real descriptor");
  int format_bytes = 0, order_bytes = 0;
  const auto format = parse_long_list(in, "real descriptor format", format_bytes);
  in.expect(',', "real descriptor");
  const auto order = parse_long_list(in, "real descriptor byte order", order_bytes);
  in.expect(')', "real descriptor");
  if (equals(format, kFormat64))
    f.type = RealType::Float64;
  else if (equals(format, kFormat32))
    f.type = RealType::Float32;
  else
    in.fail("real descriptor format",
            "IEEE float64 (64 11 52 0 1 12 0 1023) or float32 (32 8 23 0 1 9 0 127)",
            list_str(format));
  const std::size_t n = static_cast<std::size_t>(f.bytes());
  if (format_bytes != f.bytes() || order_bytes != f.bytes())
    in.fail("real descriptor byte counts", std::to_string(n) + " and " + std::to_string(n),
            std::to_string(format_bytes) + " and " + std::to_string(order_bytes));
  bool little = order.size() == n, big = order.size() == n;
  for (std::size_t i = 0; i < order.size(); ++i) {
    little = little && order[i] == static_cast<std::int64_t>(n - i);
    big = big && order[i] == static_cast<std::int64_t>(i + 1);
  }
  if (little)
    f.order = ByteOrder::Little;
  else if (big)
    f.order = ByteOrder::Big;
  else
    in.fail("real descriptor byte order",
            "(" + std::to_string(n) + " ... 1) little-endian or (1 ... " + std::to_string(n) +
                ") big-endian",
            list_str(order));
  return f;
}

std::string format_real_descriptor(const RealFormat& f) {
  const int n = f.bytes();
  std::string s = f.type == RealType::Float64 ? "((8, (64 11 52 0 1 12 0 1023)),(8, ("
                                              : "((4, (32 8 23 0 1 9 0 127)),(4, (";
  for (int i = 0; i < n; ++i) {
    if (i) s += ' ';
    s += std::to_string(f.order == ByteOrder::Little ? n - i : i + 1);
  }
  return s + ")))";
}

FabHeader parse_fab_header(std::string_view bytes, const std::string& file) {
  // The header is one short line; never scan megabytes of binary data for a newline.
  constexpr std::size_t kMaxHeader = 1024;
  const std::size_t nl = bytes.substr(0, kMaxHeader).find('\n');
  if (nl == std::string_view::npos)
    throw DataError(file + ": FAB header (expected a text line ending in a newline within " +
                    std::to_string(kMaxHeader) + " bytes, got " +
                    quote_for_message(bytes.substr(0, 16)) + ")");
  TextReader in(bytes.substr(0, nl), file);
  FabHeader h;
  const std::string magic = in.word("FAB header");
  if (magic != "FAB") in.fail("FAB header", "'FAB'", quote_for_message(magic));
  h.format = parse_real_descriptor(in);
  h.box = in.box("FAB box", kMaxIndex + 64);
  const std::int64_t cells = checked_num_cells(h.box);
  if (cells < 0 || cells > kMaxFabCells)
    in.fail("FAB box " + h.box.str() + " has " + (cells < 0 ? "over 2^62" : std::to_string(cells)) +
            " cells, more than the limit " + std::to_string(kMaxFabCells));
  h.ncomp = in.int_in("FAB component count", 1, 1 << 16);
  if (!in.at_end()) in.fail("FAB header", "end of line", quote_for_message(in.word("FAB header")));
  h.header_bytes = nl + 1;
  return h;
}

std::string format_fab_header(const RealFormat& f, const amr::Box& box, int ncomp) {
  std::string s = "FAB " + format_real_descriptor(f);
  s += "((" + std::to_string(box.lo[0]) + "," + std::to_string(box.lo[1]) + "," +
       std::to_string(box.lo[2]) + ") (" + std::to_string(box.hi[0]) + "," +
       std::to_string(box.hi[1]) + "," + std::to_string(box.hi[2]) + ") (0,0,0)) " +
       std::to_string(ncomp) + "\n";
  return s;
}

namespace {
// Doubles beyond float range become +-inf (a plain cast would be undefined behaviour).
float to_float(double v) {
  constexpr double kMax = static_cast<double>(std::numeric_limits<float>::max());
  if (v > kMax) return std::numeric_limits<float>::infinity();
  if (v < -kMax) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);
}
constexpr bool kHostLittle = std::endian::native == std::endian::little;
static_assert(std::endian::native == std::endian::little ||
              std::endian::native == std::endian::big);
} // namespace

void decode_reals(const char* bytes, std::size_t count, const RealFormat& f, double* out) {
  const bool swap = (f.order == ByteOrder::Little) != kHostLittle;
  if (f.type == RealType::Float64) {
    for (std::size_t i = 0; i < count; ++i) {
      std::uint64_t u = 0;
      std::memcpy(&u, bytes + 8 * i, 8);
      if (swap) u = __builtin_bswap64(u);
      out[i] = std::bit_cast<double>(u);
    }
  } else {
    for (std::size_t i = 0; i < count; ++i) {
      std::uint32_t u = 0;
      std::memcpy(&u, bytes + 4 * i, 4);
      if (swap) u = __builtin_bswap32(u);
      out[i] = static_cast<double>(std::bit_cast<float>(u));
    }
  }
}

void encode_reals(const std::vector<double>& values, const RealFormat& f, std::string& out) {
  const bool swap = (f.order == ByteOrder::Little) != kHostLittle;
  const std::size_t start = out.size();
  out.resize(start + values.size() * static_cast<std::size_t>(f.bytes()));
  char* p = out.data() + start;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (f.type == RealType::Float64) {
      auto u = std::bit_cast<std::uint64_t>(values[i]);
      if (swap) u = __builtin_bswap64(u);
      std::memcpy(p + 8 * i, &u, 8);
    } else {
      auto u = std::bit_cast<std::uint32_t>(to_float(values[i]));
      if (swap) u = __builtin_bswap32(u);
      std::memcpy(p + 4 * i, &u, 4);
    }
  }
}

double stored_value(double v, const RealFormat& f) {
  return f.type == RealType::Float64 ? v : static_cast<double>(to_float(v));
}

} // namespace amrvr::io
