// The browser client's rules without sockets (web/client_view.hpp, web/access.hpp): what each
// event does to a view, which events are refused and that a refused one changes nothing.
#include "core/error.hpp"
#include "gen/presets.hpp"
#include "render/scene.hpp"
#include "view/camera_controller.hpp"
#include "web/access.hpp"
#include "web/client_view.hpp"
#include "web/page_assets.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <string>

namespace web = amrvr::web;
namespace render = amrvr::render;

namespace {

struct Fixture {
  amrvr::amr::Hierarchy h = amrvr::gen::make_preset("small");
  render::Scene base = [] {
    render::Scene s;
    s.dataset = "preset:small";
    s.frame.width = 64;
    s.frame.height = 48;
    s.renderer.name = render::RendererKind::Cpu;
    return s;
  }();
  web::DataInfo info = web::data_info(base, h);
};

void check_refused(web::ClientView& v, const std::string& event, const std::string& part) {
  const std::string before = v.to_json();
  std::string what;
  try {
    v.apply(event);
  } catch (const amrvr::DataError& e) {
    what = e.what();
  }
  INFO(event);
  CHECK(what.find(part) != std::string::npos);
  CHECK(v.to_json() == before); // all or nothing
}

} // namespace

TEST_CASE("web client view: a new view is the served scene's") {
  const Fixture f;
  const web::ClientView v(f.base, f.info);
  CHECK(v.width() == 64);
  CHECK(v.height() == 48);
  CHECK(v.preset() == "viridis");
  CHECK(v.mode() == render::RenderMode::Dvr);
  CHECK(v.camera().eye == f.info.home.eye);
  const render::Scene s = v.scene(f.base, 0.5);
  CHECK(s.frame.width == 64);
  CHECK(s.tf->preset == "viridis");
  const auto hello = nlohmann::json::parse(web::hello_json(f.info, v, {}, 0.5));
  CHECK(hello["type"] == "hello");
  CHECK(hello["finest_level"] == f.h.finest_level());
  CHECK(hello["view"]["colour_bar"]["colours"].get<std::string>().size() == 64 * 6);
}

TEST_CASE("web client view: drags and keys move the camera as the native viewer's controller") {
  const Fixture f;
  web::ClientView v(f.base, f.info);
  v.apply(R"({"id": 7, "orbit": [30, -12], "pan": [4, 5], "zoom": 2, "moving": true})");
  amrvr::view::CameraController c(f.info.home, f.info.lo, f.info.hi);
  c.orbit(30, -12, 48);
  c.pan(4, 5, 64, 48);
  c.zoom(2);
  CHECK(v.camera().eye == c.camera().eye);
  CHECK(v.camera().center == c.camera().center);
  CHECK(v.id() == 7);
  CHECK(v.moving());
  // Moving frames are drawn at the reduced size, resting ones at the canvas's.
  CHECK(v.scene(f.base, 0.5).frame.width == 32);
  v.apply(R"({"moving": false, "key": "x"})");
  c.snap_to_axis(0, false);
  CHECK(v.camera().eye == c.camera().eye);
  CHECK(v.scene(f.base, 0.5).frame.height == 48);
  v.apply(R"({"key": "m"})");
  CHECK(v.mode() == render::RenderMode::Emission);
  v.apply(R"({"key": "t"})");
  CHECK(v.preset() != "viridis");
  v.apply(R"({"key": "minus"})");
  CHECK(v.max_level() == f.h.finest_level() - 1);
  v.apply(R"({"key": "r"})");
  CHECK(v.camera().eye == f.info.home.eye);
}

TEST_CASE("web client view: settings reach the scene") {
  const Fixture f;
  web::ClientView v(f.base, f.info);
  v.apply(R"({"size": [100, 80], "tf": {"preset": "magma", "range": [0.5, 1.5], "opacity": 0.7},
              "mode": "mip", "max_level": 0,
              "camera": {"eye": [3, 2, 1], "center": [0.5, 0.5, 0.5], "up": [0, 0, 1], "fov": 40}})");
  const render::Scene s = v.scene(f.base, 0.5);
  CHECK(s.frame.width == 100);
  CHECK(s.frame.height == 80);
  CHECK(s.tf->preset == "magma");
  CHECK(s.tf->opacity == 0.7);
  CHECK((*s.tf->range)[1] == 1.5);
  CHECK(s.frame.mode == render::RenderMode::Mip);
  CHECK(s.frame.max_level == 0);
  CHECK(s.frame.camera->eye == render::Vec3{3, 2, 1});
  CHECK(s.frame.camera->fov_y_deg == 40);
  CHECK(v.tf_range()[0] == 0.5);
  v.apply(R"({"tf": {"range": null}})");
  CHECK(v.tf_range()[0] == f.info.field_range_by_level[0].min); // the field's range at level 0
}

TEST_CASE("web client view: bad events are refused, naming the key, and change nothing") {
  const Fixture f;
  web::ClientView v(f.base, f.info);
  check_refused(v, "{not json", "not valid JSON");
  check_refused(v, "[1, 2]", "expected a JSON object");
  check_refused(v, R"({"colour": 1})", "colour");
  check_refused(v, R"({"size": [8, 8]})", "size");
  check_refused(v, R"({"size": [64.5, 64]})", "size");
  check_refused(v, R"({"size": [100000, 64]})", "size");
  check_refused(v, R"({"orbit": [1, 1], "mode": "xray"})", "mode"); // the orbit is undone too
  check_refused(v, R"({"max_level": 99})", "max_level");
  check_refused(v, R"({"tf": {"preset": "rainbow"}})", "tf.preset");
  check_refused(v, R"({"tf": {"preset": "scene"}})", "no transfer function of its own");
  check_refused(v, R"({"tf": {"opacity": 2}})", "tf.opacity");
  check_refused(v, R"({"tf": {"range": [2, 1]}})", "tf.range");
  check_refused(
      v, R"({"camera": {"eye": [1, 1, 1], "center": [1, 1, 1], "up": [0, 0, 1], "fov": 30}})",
      "camera");
  check_refused(
      v, R"({"camera": {"eye": [2, 1, 1], "center": [1, 1, 1], "up": [0, 0, 1], "fov": 190}})",
      "camera");
  check_refused(v, R"({"key": "f5"})", "key");
  check_refused(v, R"({"zoom": 1e9})", "zoom");
  check_refused(v, R"({"moving": 1})", "moving");
  check_refused(v, R"({"id": -1})", "id");
  check_refused(v, R"({"step": 3})", "not a time series");
  check_refused(v, R"({"orbit": [1e400, 0]})", "not valid JSON");
}

TEST_CASE("web access: addresses, tokens and the exposure rule") {
  CHECK(web::parse_http_address("127.0.0.1:8080", "--http").port == 8080);
  CHECK(web::parse_http_address("[::1]:0", "--http").host == "::1");
  CHECK_THROWS_AS((void)web::parse_http_address("127.0.0.1", "--http"), amrvr::DataError);
  CHECK_THROWS_AS((void)web::parse_http_address("127.0.0.1:99999", "--http"), amrvr::DataError);
  CHECK_THROWS_AS((void)web::parse_http_address("example.org:80", "--http"), amrvr::DataError);
  CHECK(web::is_loopback_host("127.0.0.1"));
  CHECK(web::is_loopback_host("127.1.2.3"));
  CHECK(web::is_loopback_host("::1"));
  CHECK_FALSE(web::is_loopback_host("0.0.0.0"));
  CHECK_FALSE(web::is_loopback_host("192.168.1.2"));
  CHECK(web::same_token("abcdef0123456789", "abcdef0123456789"));
  CHECK_FALSE(web::same_token("abcdef0123456788", "abcdef0123456789"));
  CHECK_FALSE(web::same_token("abcdef012345678", "abcdef0123456789"));
  CHECK_FALSE(web::same_token("", "abcdef0123456789"));
  CHECK(web::query_value("/ws?a=1&token=xyz", "token") == "xyz");
  CHECK(web::query_value("/ws?tokens=xyz", "token").empty());
  CHECK(web::target_path("/ws?token=1") == "/ws");
  const web::HttpAddress any = web::parse_http_address("0.0.0.0:8080", "--http");
  CHECK_THROWS_WITH_AS(web::check_exposure("--http", any, false, "", ""),
                       doctest::Contains("--token-file"), amrvr::DataError);
  web::check_exposure("--http", any, true, "", "");
  CHECK_THROWS_AS(web::check_exposure("--http", any, true, "cert.pem", ""), amrvr::DataError);
}

TEST_CASE("web page: the embedded files and nothing else") {
  REQUIRE(web::find_page_asset("/") != nullptr);
  CHECK(web::find_page_asset("/")->body.find("viewer.js") != std::string_view::npos);
  CHECK(web::find_page_asset("/viewer.js")->content_type.find("javascript") !=
        std::string_view::npos);
  CHECK(web::find_page_asset("/viewer.css") != nullptr);
  CHECK(web::find_page_asset("/../CMakeLists.txt") == nullptr);
  CHECK(web::find_page_asset("/index.html/") == nullptr);
}
