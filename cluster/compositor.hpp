#pragma once
// Compositing of partial images, pure (no sockets, no GPU). The distributed strategies are
// written as a data-independent Schedule (who sends which screen region to whom, per round) plus
// one per-rank step; simulate() runs all ranks in memory, and the socket transport runs the same
// step with the same schedule on each node.
#include "cluster/partial_image.hpp"

#include <cstddef>
#include <span>
#include <utility>
#include <vector>

namespace amrvr::cluster {

// BlendOp (Over, Add, Max) is in protocol.hpp: exchange plans carry it.
[[nodiscard]] constexpr bool order_matters(BlendOp op) {
  return op == BlendOp::Over;
}

enum class Strategy {
  Gather,     // every rank sends its image to rank 0, which composites in order
  Tree,       // the paper's binary tree: ceil(log2 n) rounds between adjacent ranks
  BinarySwap, // fold the ranks above the largest power of two into their neighbours, then swap
  RadixK,     // radix-k (IceT's default) with factors of n: any n, no folding
};

// dst = src OP dst, where src is the front image. Pixels are 4 floats.
void blend_pixel(float* dst_back, const float* src_front, BlendOp op);

// Composites images given back to front at one place; the result covers the bounding rectangle
// of the non-empty inputs. For Add/Max the order is irrelevant.
[[nodiscard]] PartialImage composite(std::span<const PartialImage> back_to_front, BlendOp op);

struct Transfer {
  int from = 0;
  int to = 0;
  Rect region; // the sender sends crop(its image, region)
};
struct Round {
  std::vector<Rect> keep;          // per rank: the region it keeps of its own image
  std::vector<Transfer> transfers; //
};
struct Schedule {
  Strategy strategy = Strategy::Gather;
  int ranks = 1;
  Rect region;                   // the screen region being composited
  std::vector<Round> rounds;     // after the last, rank 0 holds the whole image
  bool ends_with_gather = false; // the last round gathers owned regions at rank 0 (swap, radix-k)
};

// Factors of n, each <= max_k where possible (a prime above max_k stays one factor: direct send).
[[nodiscard]] std::vector<int> radix_factors(int n, int max_k = 8);
// `factors` (RadixK only) must multiply to `ranks`; empty means radix_factors(ranks).
[[nodiscard]] Schedule make_schedule(Strategy s, int ranks, const Rect& region,
                                     std::span<const int> factors = {});

// One rank's work in one round: what it sends for a transfer, and how it combines its kept part
// with what it received (pairs of source rank and piece). Sources are composited in rank order,
// which is back-to-front order because every schedule only merges contiguous blocks of ranks.
[[nodiscard]] PartialImage piece_to_send(const PartialImage& mine, const Transfer& t);
[[nodiscard]] PartialImage step(int rank, const Round& round, const PartialImage& mine,
                                std::vector<std::pair<int, PartialImage>> received, BlendOp op);
// The same with the rank's kept region given directly (a node knows only its own plan).
[[nodiscard]] PartialImage combine(int rank, const Rect& keep, const PartialImage& mine,
                                   std::vector<std::pair<int, PartialImage>> received, BlendOp op);

// Between nodes (session.cpp, serve()): the schedule without the final gather of swap and
// radix-k, because each node then returns the region it owns straight to the coordinator, which
// assembles the disjoint pieces; the tree ends with the whole image at rank 0 anyway.
[[nodiscard]] Schedule exchange_schedule(Strategy s, int ranks, const Rect& region);
// What `rank` holds after the schedule's last round (the region of its final piece).
[[nodiscard]] Rect final_region(const Schedule& s, int rank);
// Rank `rank`'s rounds of the schedule as its WORK carries them.
[[nodiscard]] ExchangePlan plan_for(const Schedule& s, int rank, BlendOp op, PixelFormat format,
                                    std::vector<PeerAddress> peers, std::uint32_t deadline_ms);

struct RoundStats {
  std::size_t messages = 0;
  std::size_t bytes = 0;             // pixel bytes in the wire format
  std::size_t max_rank_bytes_in = 0; // the busiest receiver's share: the round's critical path
};
struct SimulationOptions {
  PixelFormat wire = PixelFormat::Rgba16F;
  bool quantize = false; // pass every piece through the wire format, as sockets would
};
struct Simulation {
  PartialImage image; // at rank 0
  std::vector<RoundStats> rounds;
  [[nodiscard]] std::size_t total_bytes() const;
};
// images[i] is rank i's partial image; rank order is back-to-front order.
[[nodiscard]] Simulation simulate(const Schedule& schedule, std::vector<PartialImage> images,
                                  BlendOp op, const SimulationOptions& options = {});

} // namespace amrvr::cluster
