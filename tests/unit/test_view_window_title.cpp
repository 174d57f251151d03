// view::window_title: the viewer's title bar text, exactly, without a window.
#include "view/window_title.hpp"

#include <doctest/doctest.h>

#include <optional>
#include <string>

namespace view = amrvr::view;
namespace render = amrvr::render;

TEST_CASE("viewer title: structure only before the first frame, then the loading progress") {
  CHECK(view::window_title("bubble", std::nullopt, "") == "amrvr view: bubble | structure only");
  CHECK(view::window_title("bubble", std::nullopt, "loading level 1/3, 24 %") ==
        "amrvr view: bubble | structure only | loading level 1/3, 24 %");
}

TEST_CASE("viewer title: a frame's time, level, resolution, patches, memory, mode, sampling and "
          "source") {
  view::TitleFrame f;
  f.seconds = 0.0123;
  f.level = 1;
  f.finest_level = 2;
  f.full_quality = false;
  f.scale = 0.5;
  f.window_width = 800;
  f.window_height = 600;
  f.patches = 40;
  f.resident_bytes = 3u * 1048576u + 1000u;
  f.mode = render::RenderMode::Emission;
  f.sampling = render::Sampling::Linear;
  f.source_status = "rgba16f";
  CHECK(view::window_title("bubble", f, "") ==
        "amrvr view: bubble | 12 ms | level 1 of 2 | 50% of 800x600 | 40 patches | 3 MiB "
        "resident | emission linear rgba16f");
  f.full_quality = true;
  f.level = 2;
  f.scale = 1.0;
  f.seconds = 1.2344;
  f.mode = render::RenderMode::Dvr;
  f.sampling = render::Sampling::Nearest;
  CHECK(view::window_title("bubble", f, "loading level 2/3, 80 %") ==
        "amrvr view: bubble | 1234 ms | level 2 of 2 (full) | 100% of 800x600 | 40 patches | 3 "
        "MiB resident | dvr nearest rgba16f | loading level 2/3, 80 %");
}

TEST_CASE("viewer title: a long data set name and source status are kept whole") {
  view::TitleFrame f;
  f.source_status = std::string(300, 's');
  const std::string name(600, 'n');
  const std::string title = view::window_title(name, f, "");
  CHECK(title.rfind("amrvr view: " + name + " | 0 ms | level 0 of 0 | 100% of 0x0 | ", 0) == 0);
  CHECK(title.size() >= name.size() + f.source_status.size());
  CHECK(title.substr(title.size() - f.source_status.size()) == f.source_status);
}
