// amrvr patches DATASET [--max-level L] [--eye X,Y,Z | --dir X,Y,Z] [--json]: the homogenized
// patches (§3.1) in back-to-front order (§3.2), with the tree's depth, balance and build time.
#include "commands.hpp"
#include "option_parsing.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/json_reader.hpp" // GLM vectors as JSON arrays
#include "spatial/kd_tree.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

namespace amrvr::app {

void add_patches_command(CLI::App& app) {
  struct Options {
    std::string dataset, format, eye, dir;
    int max_level = -1;
    bool json = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "patches", "Homogenized grid patches (kd-tree leaves) in back-to-front order");
  cmd->add_option("DATASET", opt->dataset, kDatasetHelp)->required();
  add_format_option(*cmd, opt->format);
  cmd->add_option("--max-level", opt->max_level, "ignore levels above L (default: all)");
  auto* eye = cmd->add_option("--eye", opt->eye, "perspective eye X,Y,Z (world coordinates)");
  cmd->add_option("--dir", opt->dir,
                  "orthographic view direction X,Y,Z, from the viewer into the scene "
                  "(default without --eye: " +
                      default_view_dir_text() + ")")
      ->excludes(eye);
  cmd->add_flag("--json", opt->json,
                "JSON: dataset, max_level, depth, build_seconds, stats, view, and patches[] "
                "(grid, level, lo, hi inclusive in the level's index space, world_lo, world_hi, "
                "cost) back to front");
  cmd->callback([opt] {
    const amr::Hierarchy h = io::open_dataset(dataset_spec(opt->dataset, opt->format));
    check_max_level(h, opt->max_level);
    const spatial::KdTree tree = spatial::KdTree::build(h, opt->max_level);
    const spatial::Viewpoint view = parse_viewpoint(opt->eye, opt->dir);
    const auto order = tree.back_to_front_view(view);
    const auto& s = tree.stats();
    if (opt->json) {
      nlohmann::json out;
      out["dataset"] = h.name;
      out["max_level"] = tree.max_level();
      out["depth"] = tree.depth();
      out["build_seconds"] = s.build_seconds;
      out["stats"] = {{"leaves", s.leaves},
                      {"patches", s.patches},
                      {"empty_leaves", s.empty_leaves},
                      {"mean_leaf_depth", s.mean_leaf_depth},
                      {"log2_leaves", s.log2_leaves},
                      {"balance", s.balance},
                      {"top_balance", s.top_balance},
                      {"total_cost", tree.nodes()[0].cost}};
      out["view"] =
          view.orthographic ? nlohmann::json{{"dir", view.v}} : nlohmann::json{{"eye", view.v}};
      nlohmann::json patches = nlohmann::json::array();
      for (int i : order) {
        const spatial::Patch& p = tree.patches()[static_cast<std::size_t>(i)];
        const auto [wlo, whi] = h.world_bounds(p.grid.level, p.box);
        patches.push_back({{"grid", p.grid.index},
                           {"level", p.grid.level},
                           {"lo", p.box.lo},
                           {"hi", p.box.hi},
                           {"world_lo", wlo},
                           {"world_hi", whi},
                           {"cost", p.cost}});
      }
      out["patches"] = std::move(patches);
      std::cout << out.dump(1) << "\n";
      return;
    }
    std::printf("%s: %d patches (%d leaves, %d empty), depth %d (mean leaf depth %.1f, log2 "
                "leaves %.1f), balance %.3f (top %.3f), built in %.4f s\n",
                h.name.c_str(), s.patches, s.leaves, s.empty_leaves, tree.depth(),
                s.mean_leaf_depth, s.log2_leaves, s.balance, s.top_balance, s.build_seconds);
    std::printf("back to front for %s (%g,%g,%g):\n", view.orthographic ? "view direction" : "eye",
                view.v[0], view.v[1], view.v[2]);
    std::printf("%8s %5s %7s  %-32s %12s\n", "patch", "level", "grid", "box (level index space)",
                "cost");
    for (int i : order) {
      const spatial::Patch& p = tree.patches()[static_cast<std::size_t>(i)];
      std::printf("%8d %5d %7d  %-32s %12.6g\n", i, p.grid.level, p.grid.index, p.box.str().c_str(),
                  p.cost);
    }
  });
}

} // namespace amrvr::app
