// Compositing: known answers for the three blend operations, and every distributed strategy
// against a gather at one place for n = 1..9 ranks with random rectangles and images.
#include "cluster/compositor.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace amrvr::cluster;

namespace {

PartialImage two_pixels(const Rect& r, std::array<float, 4> a, std::array<float, 4> b) {
  PartialImage img = PartialImage::transparent(r);
  std::copy(a.begin(), a.end(), img.rgba.begin());
  std::copy(b.begin(), b.end(), img.rgba.begin() + 4);
  return img;
}

PartialImage random_image(std::mt19937& rng, const Rect& screen) {
  std::uniform_int_distribution<int> px(0, screen.w - 1), py(0, screen.h - 1);
  const int x0 = px(rng), x1 = px(rng), y0 = py(rng), y1 = py(rng);
  // Occasionally an empty image: a node whose patches are all off screen.
  const bool empty = std::uniform_int_distribution<int>(0, 9)(rng) == 0;
  const Rect r{std::min(x0, x1), std::min(y0, y1), empty ? 0 : std::abs(x1 - x0) + 1,
               std::abs(y1 - y0) + 1};
  PartialImage img = PartialImage::transparent(r);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (std::size_t i = 0; i < img.rgba.size(); i += 4) {
    const float a = u(rng);
    for (int c = 0; c < 3; ++c)
      img.rgba[i + static_cast<std::size_t>(c)] = a * u(rng);
    img.rgba[i + 3] = a;
  }
  return img;
}

float max_abs_diff(const PartialImage& a, const PartialImage& b, const Rect& region) {
  float worst = 0;
  for (int y = region.y; y < region.y + region.h; ++y)
    for (int x = region.x; x < region.x + region.w; ++x) {
      const auto pa = a.at(x, y);
      const auto pb = b.at(x, y);
      for (int c = 0; c < 4; ++c)
        worst = std::max(
            worst, std::fabs(pa[static_cast<std::size_t>(c)] - pb[static_cast<std::size_t>(c)]));
    }
  return worst;
}

} // namespace

TEST_CASE("compositor: over, add and max on two pixels") {
  // The front image covers x = 0..1, the back image x = 1..2: they overlap at x = 1.
  const PartialImage back =
      two_pixels({1, 0, 2, 1}, {0.25f, 0.5f, 0.75f, 1.0f}, {0.125f, 0, 0, 0.25f});
  const PartialImage front = two_pixels({0, 0, 2, 1}, {0, 0, 0, 0}, {0.5f, 0.25f, 0, 0.5f});
  const PartialImage in_order[] = {back, front};

  const PartialImage over = composite(in_order, BlendOp::Over);
  CHECK(over.rect == Rect{0, 0, 3, 1});
  CHECK(over.at(0, 0) == std::array<float, 4>{0, 0, 0, 0});
  CHECK(over.at(1, 0) == std::array<float, 4>{0.625f, 0.5f, 0.375f, 1.0f}); // front + 0.5 back
  CHECK(over.at(2, 0) == std::array<float, 4>{0.125f, 0, 0, 0.25f});
  // Swapping the order changes "over" (so the order checks below can fail).
  const PartialImage reversed[] = {front, back};
  CHECK(composite(reversed, BlendOp::Over).at(1, 0) ==
        std::array<float, 4>{0.25f, 0.5f, 0.75f, 1.0f}); // opaque back now in front

  const PartialImage add = composite(in_order, BlendOp::Add);
  CHECK(add.at(1, 0) == std::array<float, 4>{0.75f, 0.75f, 0.75f, 1.5f});
  CHECK(add.at(2, 0) == std::array<float, 4>{0.125f, 0, 0, 0.25f});
  const PartialImage mx = composite(in_order, BlendOp::Max);
  CHECK(mx.at(1, 0) == std::array<float, 4>{0.5f, 0.5f, 0.75f, 1.0f});
  CHECK(composite(reversed, BlendOp::Max).rgba == mx.rgba);
}

TEST_CASE("compositor: schedules have the expected rounds") {
  const Rect screen{0, 0, 64, 32};
  CHECK(make_schedule(Strategy::Gather, 1, screen).rounds.empty());
  CHECK(make_schedule(Strategy::Tree, 5, screen).rounds.size() == 3); // ceil(log2 5)
  CHECK(make_schedule(Strategy::Tree, 8, screen).rounds.size() == 3);
  CHECK(make_schedule(Strategy::BinarySwap, 8, screen).rounds.size() == 4); // 3 swaps + gather
  CHECK(make_schedule(Strategy::BinarySwap, 6, screen).rounds.size() == 4); // fold + 2 + gather
  CHECK(radix_factors(12) == std::vector<int>{4, 3});
  CHECK(radix_factors(7) == std::vector<int>{7});
  CHECK(radix_factors(16) == std::vector<int>{8, 2});
  CHECK(radix_factors(1).empty());
  CHECK(make_schedule(Strategy::RadixK, 9, screen).rounds.size() == 3); // 3 x 3, then gather
}

TEST_CASE("compositor: every strategy equals gather for n = 1..9 and random images") {
  std::mt19937 rng(2024);
  const Rect screen{-5, 3, 37, 23};
  for (int n = 1; n <= 9; ++n) {
    for (int trial = 0; trial < 3; ++trial) {
      std::vector<PartialImage> images;
      Rect region;
      for (int i = 0; i < n; ++i) {
        images.push_back(random_image(rng, screen));
        region = bounding(region, images.back().rect);
      }
      for (const BlendOp op : {BlendOp::Over, BlendOp::Add, BlendOp::Max}) {
        const PartialImage expected = composite(images, op);
        std::vector<std::pair<const char*, Schedule>> schedules = {
            {"gather", make_schedule(Strategy::Gather, n, region)},
            {"tree", make_schedule(Strategy::Tree, n, region)},
            {"binary swap", make_schedule(Strategy::BinarySwap, n, region)},
            {"radix-k", make_schedule(Strategy::RadixK, n, region)},
            {"direct send", make_schedule(Strategy::RadixK, n, region, std::vector<int>{n})}};
        if (n % 2 == 0)
          schedules.emplace_back("radix 2 x n/2", make_schedule(Strategy::RadixK, n, region,
                                                                std::vector<int>{2, n / 2}));
        for (const auto& [name, schedule] : schedules) {
          CAPTURE(n);
          CAPTURE(trial);
          CAPTURE(name);
          CAPTURE(static_cast<int>(op));
          const Simulation sim = simulate(schedule, images, op);
          // Different association orders round differently; max is exact.
          const float tol = op == BlendOp::Max ? 0.0f : op == BlendOp::Over ? 1e-6f : 4e-6f;
          CHECK(max_abs_diff(sim.image, expected, region) <= tol);
          // Nothing outside the region.
          CHECK(intersect(sim.image.rect, region) == sim.image.rect);
        }
      }
    }
  }
}

TEST_CASE("compositor: bytes sent per round, swap spreads what gather piles on one rank") {
  const Rect screen{0, 0, 64, 32};
  std::vector<PartialImage> images;
  for (int i = 0; i < 8; ++i) {
    PartialImage img = PartialImage::transparent(screen);
    std::fill(img.rgba.begin(), img.rgba.end(), 0.01f * static_cast<float>(i + 1));
    images.push_back(img);
  }
  const std::size_t image_bytes = screen.area() * 8; // float16 RGBA
  const Simulation gather =
      simulate(make_schedule(Strategy::Gather, 8, screen), images, BlendOp::Over);
  REQUIRE(gather.rounds.size() == 1);
  CHECK(gather.rounds[0].messages == 7);
  CHECK(gather.total_bytes() == 7 * image_bytes);
  CHECK(gather.rounds[0].max_rank_bytes_in == 7 * image_bytes);

  const Simulation swap =
      simulate(make_schedule(Strategy::BinarySwap, 8, screen), images, BlendOp::Over);
  REQUIRE(swap.rounds.size() == 4);
  CHECK(swap.rounds[0].bytes == 8 * image_bytes / 2);
  CHECK(swap.rounds[0].max_rank_bytes_in == image_bytes / 2);
  CHECK(swap.rounds[1].max_rank_bytes_in == image_bytes / 4);
  CHECK(swap.rounds[2].max_rank_bytes_in == image_bytes / 8);
  CHECK(swap.rounds[3].max_rank_bytes_in == 7 * image_bytes / 8);
  std::size_t critical = 0;
  for (const auto& r : swap.rounds)
    critical += r.max_rank_bytes_in;
  CHECK(critical < gather.rounds[0].max_rank_bytes_in / 3);

  // Cropping: images covering only the left half send nothing for the right half.
  std::vector<PartialImage> left;
  for (const auto& img : images)
    left.push_back(crop(img, {0, 0, 32, 32}));
  const Simulation sparse =
      simulate(make_schedule(Strategy::BinarySwap, 8, screen), left, BlendOp::Over);
  // Only the 4 ranks keeping the (empty) right half send: their left half.
  CHECK(sparse.rounds[0].bytes == 4 * left[0].rect.area() * 8);
}

TEST_CASE("compositor: float16 on the wire stays within 5e-3 of float32 gather") {
  std::mt19937 rng(99);
  const Rect screen{0, 0, 40, 30};
  std::vector<PartialImage> images;
  Rect region;
  for (int i = 0; i < 7; ++i) {
    images.push_back(random_image(rng, screen));
    region = bounding(region, images.back().rect);
  }
  const PartialImage expected = composite(images, BlendOp::Over);
  SimulationOptions wire;
  wire.quantize = true;
  for (const Strategy s : {Strategy::Tree, Strategy::BinarySwap, Strategy::RadixK}) {
    const Simulation sim = simulate(make_schedule(s, 7, region), images, BlendOp::Over, wire);
    const float err = max_abs_diff(sim.image, expected, region);
    CHECK(err <= 5e-3f);
    CHECK(err > 0.0f); // the quantisation really happened
  }
}

TEST_CASE("partial image: crop, trim and the wire round trip") {
  PartialImage img = PartialImage::transparent({2, 3, 4, 3});
  img.pixel(3, 4)[0] = 0.5f;
  img.pixel(4, 4)[3] = 1.0f / 3.0f;
  const PartialImage t = trim(img);
  CHECK(t.rect == Rect{3, 4, 2, 1});
  CHECK(t.at(4, 4)[3] == 1.0f / 3.0f);
  CHECK(trim(PartialImage::transparent({0, 0, 3, 3})).rect.empty());
  CHECK(crop(img, {10, 10, 5, 5}).rect.empty());
  CHECK(crop(img, {0, 0, 4, 5}).rect == Rect{2, 3, 2, 2});

  const Result exact = to_result(5, 0, img, PixelFormat::Rgba32F);
  CHECK(exact.pixels.size() == 12 * 16);
  CHECK(from_result(decode(encode(exact)) == Message{exact} ? exact : Result{}).rgba == img.rgba);
  const PartialImage half = from_result(to_result(5, 0, img, PixelFormat::Rgba16F));
  CHECK(half.at(3, 4)[0] == 0.5f);
  CHECK(std::fabs(half.at(4, 4)[3] - 1.0f / 3.0f) < 2e-4f);
  CHECK_THROWS_AS((void)unpack_pixels({0, 0, 2, 2}, PixelFormat::Rgba16F, "short"),
                  amrvr::ProtocolError);
}
