#pragma once
// Splitting a grid into pieces that each fit one 3D image: a grid longer than
// maxImageDimension3D along any axis is split, not refused (issue 4). Pure integer work on boxes,
// unit-tested without a GPU.
#include "amr/box.hpp"

#include <array>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace amrvr::vk {

struct BoxPiece {
  amr::Box owned;  // cells this piece is responsible for; the pieces' owned boxes tile the grid
  amr::Box stored; // cells its image holds: owned grown by the overlap, clipped to the grid
};

// Pieces of `box` whose stored boxes are at most `max_dim` cells along every axis. `overlap`
// cells of neighbour data are stored on each interior side so that linear sampling across a piece
// boundary sees the same values as the unsplit grid. Pieces along an axis differ in length by at
// most one cell, x varies fastest. A box that fits is returned as one piece.
inline std::vector<BoxPiece> split_box(const amr::Box& box, int max_dim, int overlap = 0) {
  if (box.empty()) return {};
  if (overlap < 0 || max_dim <= 2 * overlap)
    throw std::runtime_error("split_box: maxImageDimension3D " + std::to_string(max_dim) +
                             " leaves no room for an overlap of " + std::to_string(overlap) +
                             " cells per side");
  // Per axis: [lo, hi] of each owned interval.
  std::array<std::vector<std::pair<int, int>>, 3> cuts;
  for (int d = 0; d < 3; ++d) {
    const int len = box.length(d);
    int n = 1;
    if (len > max_dim) {
      const int inner = max_dim - 2 * overlap; // an interior piece stores overlap on both sides
      n = (len + inner - 1) / inner;
    }
    const int base = len / n;
    const int extra = len % n;
    int lo = box.lo[d];
    for (int i = 0; i < n; ++i) {
      const int l = base + (i < extra ? 1 : 0);
      cuts[d].emplace_back(lo, lo + l - 1);
      lo += l;
    }
  }
  std::vector<BoxPiece> pieces;
  for (const auto& [z0, z1] : cuts[2])
    for (const auto& [y0, y1] : cuts[1])
      for (const auto& [x0, x1] : cuts[0]) {
        BoxPiece p;
        p.owned = amr::Box{{x0, y0, z0}, {x1, y1, z1}};
        p.stored = p.owned.grow(overlap).intersect(box);
        pieces.push_back(p);
      }
  return pieces;
}

} // namespace amrvr::vk
