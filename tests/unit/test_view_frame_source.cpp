// view::CpuFrameSource: the viewer's CPU frames are the CPU renderer's, drawn from the tree the
// viewer hands over.
#include "view/frame_source.hpp"

#include "gen/presets.hpp"

#include <doctest/doctest.h>

using namespace amrvr;

TEST_CASE("viewer frame source: the CPU source draws the frame's tree as render_cpu does") {
  const amr::Hierarchy h = gen::make_preset("small");
  render::FrameDescription d;
  d.width = 24;
  d.height = 16;
  const render::ResolvedFrame rf = render::resolve(d, h);
  const spatial::KdTree tree = spatial::KdTree::build(h, rf.max_level);
  render::CpuRenderOptions options;
  options.threads = 1;
  view::CpuFrameSource source(h, options);
  int tree_calls = 0;
  const render::Scene scene;
  const view::SourceFrame f = source.render({rf,
                                             [&]() -> const spatial::KdTree& {
                                               ++tree_calls;
                                               return tree;
                                             },
                                             scene, false});
  const render::CpuRenderResult expected = render::render_cpu(h, tree, rf, options);
  CHECK(tree_calls == 1);
  CHECK_FALSE(f.display); // the viewer makes the display pixels
  CHECK(f.patches == expected.stats.patches);
  REQUIRE(f.image.rgba.size() == expected.image.rgba.size());
  CHECK(f.image.rgba == expected.image.rgba);
  CHECK(source.name() == "cpu");
}
