// amrvr decompose DATASET --nodes N|A..B [--method cost-range|domain-block|both] [--eye X,Y,Z |
// --dir X,Y,Z] [--max-level L] [--json]: how the patches of the kd-tree split over N rendering
// nodes (§3.3): load imbalance, the grids each node loads, replication.
#include "commands.hpp"
#include "option_parsing.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/json_reader.hpp" // GLM vectors as JSON arrays
#include "spatial/decomposition.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

namespace amrvr::app {
namespace {

// "N" or "A..B" (inclusive), 1 <= A <= B <= 4096.
std::pair<int, int> parse_nodes(const std::string& text) {
  std::istringstream in(text);
  int a = 0, b = 0;
  std::string rest;
  bool ok = static_cast<bool>(in >> a);
  b = a;
  if (ok && in.peek() == '.') {
    char d1 = 0, d2 = 0;
    ok = (in >> d1 >> d2 >> b) && d1 == '.' && d2 == '.';
  }
  if (!ok || (in >> rest) || a < 1 || b < a || b > 4096)
    throw DataError("--nodes: expected N or A..B with 1 <= A <= B <= 4096, got '" + text + "'");
  return {a, b};
}

nlohmann::json to_json(const spatial::Decomposition& d) {
  nlohmann::json nodes = nlohmann::json::array();
  for (int i = 0; i < d.num_nodes; ++i) {
    const auto k = static_cast<std::size_t>(i);
    nlohmann::json grids = nlohmann::json::array();
    for (const auto& g : d.node_grids[k])
      grids.push_back({g.level, g.index});
    nodes.push_back({{"node", i},
                     {"cost", d.node_cost[k]},
                     {"patches", d.node_patches[k].size()},
                     {"grids_loaded", d.node_grids[k].size()},
                     {"grids", std::move(grids)}});
  }
  return {{"method", spatial::to_string(d.method)},
          {"nodes", d.num_nodes},
          {"imbalance", d.imbalance},
          {"replication", d.replication},
          {"total_cost", d.total_cost},
          {"distinct_grids", d.distinct_grids},
          {"grid_loads", d.grid_loads},
          {"compositing_order", d.compositing_order},
          {"per_node", std::move(nodes)}};
}

} // namespace

void add_decompose_command(CLI::App& app) {
  struct Options {
    std::string dataset, format, eye, dir, nodes, method = "both";
    int max_level = -1;
    bool json = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "decompose", "Split the patches over N rendering nodes: load imbalance, grids per node, "
                   "replication (§3.3)");
  cmd->add_option("DATASET", opt->dataset, kDatasetHelp)->required();
  add_format_option(*cmd, opt->format);
  cmd->add_option("--nodes", opt->nodes, "number of rendering nodes N, or a range A..B")
      ->required();
  cmd->add_option("--method", opt->method, "cost-range, domain-block or both")
      ->capture_default_str();
  cmd->add_option("--max-level", opt->max_level, "ignore levels above L (default: all)");
  auto* eye = cmd->add_option("--eye", opt->eye, "perspective eye X,Y,Z (world coordinates)");
  cmd->add_option("--dir", opt->dir,
                  "orthographic view direction X,Y,Z (default without --eye: " +
                      default_view_dir_text() + ")")
      ->excludes(eye);
  cmd->add_flag("--json", opt->json,
                "JSON: dataset, view, results[] with method, nodes, imbalance (max/mean cost), "
                "replication (grid loads / distinct grids), compositing_order, per_node[]");
  cmd->callback([opt] {
    const auto [n0, n1] = parse_nodes(opt->nodes);
    std::vector<spatial::DecompositionMethod> methods;
    if (opt->method == "both")
      methods = {spatial::DecompositionMethod::CostRange,
                 spatial::DecompositionMethod::DomainBlock};
    else
      methods = {spatial::parse_decomposition_method(opt->method)};
    const amr::Hierarchy h = io::open_dataset(dataset_spec(opt->dataset, opt->format));
    check_max_level(h, opt->max_level);
    const spatial::KdTree tree = spatial::KdTree::build(h, opt->max_level);
    const spatial::Viewpoint view = parse_viewpoint(opt->eye, opt->dir);
    nlohmann::json results = nlohmann::json::array();
    if (!opt->json) {
      std::printf("%s: %zu patches of %lld grids, kd-tree depth %d; %s (%g,%g,%g)\n",
                  h.name.c_str(), tree.patches().size(), static_cast<long long>(h.num_grids()),
                  tree.depth(), view.orthographic ? "view direction" : "eye", view.v[0], view.v[1],
                  view.v[2]);
      std::printf("%-13s %5s %10s %12s %22s\n", "method", "nodes", "imbalance", "replication",
                  "grids/node min/mean/max");
    }
    for (const auto m : methods) {
      for (int n = n0; n <= n1; ++n) {
        const spatial::Decomposition d = spatial::decompose(tree, m, n, view);
        if (opt->json) {
          results.push_back(to_json(d));
          continue;
        }
        std::size_t gmin = d.node_grids[0].size(), gmax = 0;
        for (const auto& g : d.node_grids) {
          gmin = std::min(gmin, g.size());
          gmax = std::max(gmax, g.size());
        }
        std::printf("%-13s %5d %10.3f %12.3f %8zu/%7.1f/%5zu\n", spatial::to_string(m).c_str(), n,
                    d.imbalance, d.replication, gmin, static_cast<double>(d.grid_loads) / n, gmax);
      }
    }
    if (opt->json) {
      nlohmann::json out;
      out["dataset"] = h.name;
      out["max_level"] = tree.max_level();
      out["view"] =
          view.orthographic ? nlohmann::json{{"dir", view.v}} : nlohmann::json{{"eye", view.v}};
      out["results"] = std::move(results);
      std::cout << out.dump(1) << "\n";
    }
  });
}

} // namespace amrvr::app
