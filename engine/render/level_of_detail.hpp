#pragma once
// Screen-space level of detail (issue 15, the paper's §5 multiresolution made automatic): each
// region is drawn at the coarsest level whose cells still project to at most `lod_pixels` pixels.
// A grid of level L > 0 is kept exactly when the cells of level L - 1 project to more than
// `lod_pixels` pixels somewhere in it (at its nearest depth from the eye); finer grids then show
// the averaged-down coarse values that AMR files hold under them. Proper nesting makes the choice
// consistent: a kept grid's coarser grids lie nearer or as near and have larger cells, so they are
// kept too. Off (lod_pixels = 0) the tree is the full hierarchy's, exact at every level.
#include "amr/hierarchy.hpp"
#include "render/camera.hpp"
#include "render/frame.hpp"
#include "spatial/kd_tree.hpp"

namespace amrvr::render {

// The grids that level of detail keeps for this camera and image height (keep[level][grid]).
[[nodiscard]] spatial::KdTree::GridMask lod_grids(const amr::Hierarchy& h, const CameraFrame& cam,
                                                  int height_px, double lod_pixels, int max_level);

// The kd-tree a frame is drawn from: the hierarchy up to rf.max_level, reduced by
// rf.desc.lod_pixels when that is > 0. Every renderer and command builds its tree here.
[[nodiscard]] spatial::KdTree frame_tree(const amr::Hierarchy& h, const ResolvedFrame& rf);

} // namespace amrvr::render
