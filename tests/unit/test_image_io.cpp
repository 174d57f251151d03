// PNG and .npy round trips, numpy's view of our .npy files, and errors that name the file.
#include "io/image.hpp"

#include "core/error.hpp"
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

using namespace amrvr;

TEST_CASE("Image IO: PNG round trip keeps every byte and the row order") {
  test::TempDir dir("amrvr-png");
  const int w = 7, h = 5;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w * h * 4));
  for (std::size_t i = 0; i < px.size(); ++i)
    px[i] = static_cast<std::uint8_t>((i * 37 + 11) % 256);
  io::write_png(dir / "a.png", w, h, px);
  const auto back = io::read_png(dir / "a.png");
  CHECK(back.width == w);
  CHECK(back.height == h);
  CHECK(back.rgba == px);
  { std::ofstream(dir / "bad.png") << "not a png"; }
  try {
    (void)io::read_png(dir / "bad.png");
    FAIL("no throw");
  } catch (const DataError& e) {
    CHECK(std::string(e.what()).find("bad.png") != std::string::npos);
  }
}

TEST_CASE("Image IO: .npy float32 round trip, and numpy loads it with the same shape and values") {
  test::TempDir dir("amrvr-npy");
  const std::size_t h = 3, w = 5;
  std::vector<float> data(h * w * 4);
  for (std::size_t i = 0; i < data.size(); ++i)
    data[i] = static_cast<float>(i) * 0.25f - 3.0f;
  data[7] = std::nanf("");
  io::write_npy(dir / "img.npy", data, {h, w, 4});
  const auto back = io::read_npy(dir / "img.npy");
  CHECK(back.shape == std::vector<std::size_t>{h, w, 4});
  REQUIRE(back.data.size() == data.size());
  for (std::size_t i = 0; i < data.size(); ++i)
    CHECK((back.data[i] == data[i] || (std::isnan(back.data[i]) && std::isnan(data[i]))));
  // The header length keeps the data 64-byte aligned (NEP 1).
  CHECK(std::filesystem::file_size(dir / "img.npy") % 64 == (data.size() * 4) % 64);

  io::write_npy(dir / "one.npy", std::vector<float>{1.5f, 2.5f}, {2});
  CHECK(io::read_npy(dir / "one.npy").shape == std::vector<std::size_t>{2});

  if (std::filesystem::exists("/usr/bin/python3")) {
    std::string out;
    const std::string cmd = "/usr/bin/python3 -c \"import numpy as n; a = n.load('" +
                            (dir / "img.npy").string() +
                            "'); print(a.shape, a.dtype, a[1, 2, 3], a[2, 4, 0]); print(n.load('" +
                            (dir / "one.npy").string() + "').tolist())\"";
    REQUIRE(test::run_command(cmd, &out) == 0);
    const auto v = [&](std::size_t j, std::size_t i, std::size_t c) {
      return data[(j * w + i) * 4 + c];
    };
    CHECK(out.find("(3, 5, 4) float32") != std::string::npos);
    CHECK(out.find(std::to_string(v(1, 2, 3)).substr(0, 4)) != std::string::npos);
    CHECK(out.find("[1.5, 2.5]") != std::string::npos);
    // And numpy's own float64 file reads back.
    const std::string mk = "/usr/bin/python3 -c \"import numpy as n; n.save('" +
                           (dir / "np.npy").string() +
                           "', n.arange(6, dtype='<f8').reshape(2, 3))\"";
    REQUIRE(test::run_command(mk) == 0);
    const auto np = io::read_npy(dir / "np.npy");
    CHECK(np.shape == std::vector<std::size_t>{2, 3});
    CHECK(np.data[5] == 5.0f);
  }
}

TEST_CASE("Image IO: broken .npy files are DataErrors naming the file") {
  test::TempDir dir("amrvr-npy-bad");
  const std::vector<float> data(8, 1.0f);
  io::write_npy(dir / "ok.npy", data, {2, 4});
  std::string bytes;
  {
    std::ifstream in(dir / "ok.npy", std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    bytes = s.str();
  }
  auto write = [&](const std::string& name, const std::string& content) {
    std::ofstream(dir / name, std::ios::binary) << content;
    return dir / name;
  };
  const std::vector<std::filesystem::path> bad = {
      write("magic.npy", "NOTNUMPY" + bytes.substr(8)),
      write("short.npy", bytes.substr(0, bytes.size() - 5)),
      write("dtype.npy",
            [&] {
              std::string b = bytes;
              b.replace(b.find("<f4"), 3, "<i4");
              return b;
            }()),
      dir / "missing.npy",
  };
  for (const auto& p : bad) {
    CAPTURE(p.string());
    try {
      (void)io::read_npy(p);
      FAIL("no throw");
    } catch (const DataError& e) {
      CHECK(std::string(e.what()).find(p.filename().string()) != std::string::npos);
    }
  }
}

TEST_CASE("read_npy refuses a shape whose product wraps around, before it allocates") {
  // 2^32 * 2^32 is 0 in 64 bits: a size check after multiplying would pass it and return an
  // array whose shape promises values that were never read.
  test::TempDir dir("npy_overflow");
  const std::string header =
      "{'descr': '<f4', 'fortran_order': False, 'shape': (4294967296, 4294967296, 2), }\n";
  const char len[2] = {static_cast<char>(header.size() & 0xff),
                       static_cast<char>(header.size() >> 8)};
  const auto path = dir.path() / "wrap.npy";
  std::ofstream(path, std::ios::binary) << std::string("\x93NUMPY\x01\x00", 8)
                                        << std::string(len, 2) << header << std::string(64, '\0');
  try {
    (void)io::read_npy(path);
    FAIL("no throw");
  } catch (const DataError& e) {
    CHECK(std::string(e.what()).find("wrap.npy") != std::string::npos);
    CHECK(std::string(e.what()).find("too large") != std::string::npos);
  }
}
