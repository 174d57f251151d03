// amrvr: one binary, every subcommand. Errors from bad input or the environment end here as
// "error: …" and a non-zero exit.
#include "commands.hpp"

#include "core/error.hpp"

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  CLI::App app{"amrvr: direct volume rendering of AMR hierarchies (Kreylos et al.)", "amrvr"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "amrvr " AMRVR_VERSION);
  // One line per subcommand (declared in commands.hpp, defined in cmd_<name>.cpp).
  amrvr::app::add_info_command(app);
  amrvr::app::add_devices_command(app);
  amrvr::app::add_gen_command(app);
  amrvr::app::add_render_command(app);
  amrvr::app::add_patches_command(app);
  amrvr::app::add_decompose_command(app);
  amrvr::app::add_bench_command(app);
  amrvr::app::add_node_command(app);
  amrvr::app::add_coordinator_command(app);
  amrvr::app::add_cluster_command(app);
  amrvr::app::add_keygen_command(app);
  amrvr::app::add_view_command(app);
  amrvr::app::add_serve_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const amrvr::DataError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
