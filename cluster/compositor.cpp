#include "cluster/compositor.hpp"

#include <algorithm>

namespace amrvr::cluster {
namespace {

// Splits r into k slabs along its longer axis, as evenly as integers allow.
std::vector<Rect> split(const Rect& r, int k) {
  std::vector<Rect> out;
  const bool along_x = r.w >= r.h;
  const std::int64_t len = along_x ? r.w : r.h;
  for (int j = 0; j < k; ++j) {
    const auto a = static_cast<std::int32_t>(len * j / k);
    const auto b = static_cast<std::int32_t>(len * (j + 1) / k);
    out.push_back(along_x ? Rect{r.x + a, r.y, b - a, r.h} : Rect{r.x, r.y + a, r.w, b - a});
  }
  return out;
}

Round empty_round(int ranks) {
  Round r;
  r.keep.assign(static_cast<std::size_t>(ranks), Rect{});
  return r;
}

// Radix-k over the ranks in `active` (contiguous blocks, in order), then a gather of the owned
// regions to active[0].
void radix_k(Schedule& s, const std::vector<int>& active, std::span<const int> factors) {
  const std::size_t m = active.size();
  std::vector<Rect> owned(m, s.region);
  std::size_t stride = 1;
  for (const int k : factors) {
    Round round = empty_round(s.ranks);
    std::vector<Rect> next(m);
    for (std::size_t a = 0; a < m; ++a) {
      const auto ku = static_cast<std::size_t>(k);
      const std::size_t digit = (a / stride) % ku;
      const std::size_t base = a - digit * stride;
      const auto pieces = split(owned[a], k);
      for (std::size_t j = 0; j < ku; ++j)
        if (j != digit)
          round.transfers.push_back({active[a], active[base + j * stride], pieces[j]});
      next[a] = pieces[digit];
      round.keep[static_cast<std::size_t>(active[a])] = pieces[digit];
    }
    owned = std::move(next);
    stride *= static_cast<std::size_t>(k);
    s.rounds.push_back(std::move(round));
  }
  if (m > 1) {
    Round gather = empty_round(s.ranks);
    gather.keep[static_cast<std::size_t>(active[0])] = s.region;
    for (std::size_t a = 1; a < m; ++a)
      gather.transfers.push_back({active[a], active[0], owned[a]});
    s.rounds.push_back(std::move(gather));
    s.ends_with_gather = true;
  }
}

} // namespace

void blend_pixel(float* dst, const float* src, BlendOp op) {
  switch (op) {
  case BlendOp::Over: {
    const float t = 1.0f - src[3];
    for (int c = 0; c < 4; ++c)
      dst[c] = src[c] + t * dst[c];
    return;
  }
  case BlendOp::Add:
    for (int c = 0; c < 4; ++c)
      dst[c] += src[c];
    return;
  case BlendOp::Max:
    for (int c = 0; c < 4; ++c)
      dst[c] = std::max(dst[c], src[c]);
    return;
  }
}

PartialImage composite(std::span<const PartialImage> back_to_front, BlendOp op) {
  Rect box;
  for (const auto& img : back_to_front)
    box = bounding(box, img.rect);
  PartialImage out = PartialImage::transparent(box);
  for (const auto& img : back_to_front) {
    if (img.rect.empty()) continue;
    for (int y = img.rect.y; y < img.rect.y + img.rect.h; ++y)
      for (int x = img.rect.x; x < img.rect.x + img.rect.w; ++x)
        blend_pixel(out.pixel(x, y), img.pixel(x, y), op);
  }
  return out;
}

std::vector<int> radix_factors(int n, int max_k) {
  AMRVR_ASSERT(n >= 1 && max_k >= 2);
  std::vector<int> primes;
  int rest = n;
  for (int p = 2; p * p <= rest; ++p)
    while (rest % p == 0) {
      primes.push_back(p);
      rest /= p;
    }
  if (rest > 1) primes.push_back(rest);
  // Merge small primes greedily into factors up to max_k: fewer rounds, same per-rank traffic.
  std::vector<int> out;
  for (const int p : primes) {
    if (!out.empty() && out.back() * p <= max_k)
      out.back() *= p;
    else
      out.push_back(p);
  }
  return out;
}

Schedule make_schedule(Strategy strategy, int ranks, const Rect& region,
                       std::span<const int> factors) {
  AMRVR_ASSERT(ranks >= 1);
  Schedule s;
  s.strategy = strategy;
  s.ranks = ranks;
  s.region = region;
  const auto nu = static_cast<std::size_t>(ranks);
  switch (strategy) {
  case Strategy::Gather: {
    if (ranks == 1) break;
    Round r = empty_round(ranks);
    r.keep[0] = region;
    for (int i = 1; i < ranks; ++i)
      r.transfers.push_back({i, 0, region});
    s.rounds.push_back(std::move(r));
    break;
  }
  case Strategy::Tree:
    for (int stride = 1; stride < ranks; stride *= 2) {
      Round r = empty_round(ranks);
      for (int i = 0; i < ranks; i += 2 * stride) {
        r.keep[static_cast<std::size_t>(i)] = region;
        if (i + stride < ranks) r.transfers.push_back({i + stride, i, region});
      }
      s.rounds.push_back(std::move(r));
    }
    break;
  case Strategy::BinarySwap: {
    int p = 1;
    while (p * 2 <= ranks)
      p *= 2;
    const int extra = ranks - p;
    std::vector<int> active;
    if (extra > 0) {
      // Rank 2k+1 folds into 2k for k < extra: adjacent, so the order survives.
      Round fold = empty_round(ranks);
      for (int i = 0; i < ranks; ++i)
        fold.keep[static_cast<std::size_t>(i)] = region;
      for (int k = 0; k < extra; ++k) {
        fold.transfers.push_back({2 * k + 1, 2 * k, region});
        fold.keep[static_cast<std::size_t>(2 * k + 1)] = Rect{};
      }
      s.rounds.push_back(std::move(fold));
    }
    for (int i = 0; i < ranks; ++i)
      if (i >= 2 * extra || i % 2 == 0) active.push_back(i);
    std::vector<int> twos;
    for (int q = p; q > 1; q /= 2)
      twos.push_back(2);
    radix_k(s, active, twos);
    break;
  }
  case Strategy::RadixK: {
    std::vector<int> f(factors.begin(), factors.end());
    if (f.empty()) f = radix_factors(ranks);
    int product = 1;
    for (const int k : f) {
      AMRVR_ASSERT(k >= 1);
      product *= k;
    }
    AMRVR_ASSERT_MSG(product == ranks, "radix-k factors must multiply to the rank count");
    std::vector<int> active(nu);
    for (std::size_t i = 0; i < nu; ++i)
      active[i] = static_cast<int>(i);
    radix_k(s, active, f);
    break;
  }
  }
  return s;
}

PartialImage piece_to_send(const PartialImage& mine, const Transfer& t) {
  return crop(mine, t.region);
}

PartialImage step(int rank, const Round& round, const PartialImage& mine,
                  std::vector<std::pair<int, PartialImage>> received, BlendOp op) {
  return combine(rank, round.keep[static_cast<std::size_t>(rank)], mine, std::move(received), op);
}

PartialImage combine(int rank, const Rect& keep, const PartialImage& mine,
                     std::vector<std::pair<int, PartialImage>> received, BlendOp op) {
  received.emplace_back(rank, crop(mine, keep));
  std::stable_sort(received.begin(), received.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<PartialImage> ordered;
  ordered.reserve(received.size());
  for (auto& r : received)
    ordered.push_back(std::move(r.second));
  return composite(ordered, op);
}

Schedule exchange_schedule(Strategy strategy, int ranks, const Rect& region) {
  Schedule s = make_schedule(strategy, ranks, region);
  if (s.ends_with_gather) {
    s.rounds.pop_back();
    s.ends_with_gather = false;
  }
  return s;
}

Rect final_region(const Schedule& s, int rank) {
  if (s.rounds.empty()) return rank == 0 ? s.region : Rect{};
  return s.rounds.back().keep[static_cast<std::size_t>(rank)];
}

ExchangePlan plan_for(const Schedule& s, int rank, BlendOp op, PixelFormat format,
                      std::vector<PeerAddress> peers, std::uint32_t deadline_ms) {
  AMRVR_ASSERT(rank >= 0 && rank < s.ranks && peers.size() == static_cast<std::size_t>(s.ranks));
  ExchangePlan p;
  p.rank = static_cast<std::uint32_t>(rank);
  p.ranks = static_cast<std::uint32_t>(s.ranks);
  p.op = op;
  p.format = format;
  p.deadline_ms = deadline_ms;
  p.peers = std::move(peers);
  for (const auto& round : s.rounds) {
    PlanRound r;
    r.keep = round.keep[static_cast<std::size_t>(rank)];
    for (const auto& t : round.transfers) {
      if (t.from == rank) r.sends.push_back({static_cast<std::uint32_t>(t.to), t.region});
      if (t.to == rank) r.receives.push_back(static_cast<std::uint32_t>(t.from));
    }
    p.rounds.push_back(std::move(r));
  }
  return p;
}

std::size_t Simulation::total_bytes() const {
  std::size_t sum = 0;
  for (const auto& r : rounds)
    sum += r.bytes;
  return sum;
}

Simulation simulate(const Schedule& schedule, std::vector<PartialImage> images, BlendOp op,
                    const SimulationOptions& options) {
  AMRVR_ASSERT(images.size() == static_cast<std::size_t>(schedule.ranks));
  const auto nu = images.size();
  Simulation sim;
  for (const auto& round : schedule.rounds) {
    std::vector<std::vector<std::pair<int, PartialImage>>> inbox(nu);
    std::vector<std::size_t> bytes_in(nu, 0);
    RoundStats stats;
    for (const auto& t : round.transfers) {
      PartialImage piece = piece_to_send(images[static_cast<std::size_t>(t.from)], t);
      if (options.quantize)
        piece = unpack_pixels(piece.rect, options.wire, pack_pixels(piece, options.wire));
      const std::size_t bytes = piece.rect.area() * bytes_per_pixel(options.wire);
      ++stats.messages;
      stats.bytes += bytes;
      bytes_in[static_cast<std::size_t>(t.to)] += bytes;
      inbox[static_cast<std::size_t>(t.to)].emplace_back(t.from, std::move(piece));
    }
    for (std::size_t r = 0; r < nu; ++r)
      images[r] = step(static_cast<int>(r), round, images[r], std::move(inbox[r]), op);
    stats.max_rank_bytes_in = *std::max_element(bytes_in.begin(), bytes_in.end());
    sim.rounds.push_back(stats);
  }
  sim.image = std::move(images[0]);
  return sim;
}

} // namespace amrvr::cluster
