#pragma once
// The AMR grid structure blended into a rendering, as in the paper's Figure 2: the twelve edges
// of every grid box of the levels the frame uses (up to its max level) drawn as one-pixel lines
// coloured by level and composited over the image. CPU line drawing on the final image: the
// same for every renderer (the viewer, `render --grid-overlay`).
#include "amr/hierarchy.hpp"
#include "render/frame.hpp"

#include <array>

namespace amrvr::render {

// Straight RGB and opacity of the lines of `level` (a fixed palette, repeating after 8 levels).
[[nodiscard]] std::array<double, 4> grid_overlay_color(int level);

// Blends the edges into `img` (premultiplied RGBA, the frame's size and camera): each covered
// pixel becomes c·a + (1 - a)·pixel for colour and a + (1 - a)·alpha for alpha. A pixel is covered
// when a line's DDA step lands in it. Edges behind a perspective eye are clipped at a near plane.
// Returns the number of pixels written (a pixel crossed twice counts twice).
std::size_t draw_grid_overlay(Image& img, const amr::Hierarchy& h, const ResolvedFrame& f);

} // namespace amrvr::render
