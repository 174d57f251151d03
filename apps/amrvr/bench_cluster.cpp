// amrvr bench cluster: one frame on 1, 2, 4, 8 local render nodes (`amrvr node` processes,
// LP_NUM_THREADS=1 each), gather compositing. Per node count: frame time split into prepare
// (kd-tree, decomposition), render + transfer (WORK out until the last RESULT in) and composite;
// pixel bytes gathered; load imbalance measured (slowest part / mean part) and estimated (cost);
// grids loaded per node. Then a model for 16..1024 nodes on 100 Mbit/s, 10 and 100 Gbit/s links.
//
// The model (gather at the coordinator, one GPU per node):
//   frame(n) = render(n) + transfer(n) + composite(n)
//   render(n)    = t_fixed + t_cost · max node cost(n)   max node cost from the real decomposition
//                                                        of this kd-tree for n nodes
//   transfer(n)  = bytes(n) / link + n · 50 µs          bytes(n) = n · b₁ · n^(−p): partial image
//                                                        bytes per node fitted to the measured runs
//   composite(n) = t_px · pixels(n)                      pixels(n) = bytes(n) / 8 (float16 RGBA)
// t_fixed and t_cost come from the 1- and 2-node runs; t_px from all runs. This machine has few
// cores, so n nodes here share them: the check against the measured 1..8 node runs uses
// render_here(n) = t_fixed + t_cost · max(max node cost(n), total cost / cores) (more nodes than
// cores cannot render faster than the cores allow) and a loopback link taken as free. On a machine
// shared with other work, more node processes also get a larger share of the CPU, which this
// check does not model. The model knows nothing of what 16..1024 GPUs would contend
// for (file system, coordinator NIC queueing); it is a lower bound for gather, which the
// coordinator's link and compositing limit once n grows.
#include "cluster_cli.hpp"

#include "cluster/local_nodes.hpp"
#include "core/error.hpp"
#include "io/dataset.hpp"
#include "spatial/kd_tree.hpp"
#include "spatial/decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <thread>

namespace amrvr::app {
namespace {

struct BenchClusterOptions {
  std::string dataset = "preset:bubble";
  int size = 256;
  int max_level = -1;
  std::string nodes = "1,2,4,8";
  int repeats = 3;
  std::string decomposition = "cost-range";
};

struct Measured {
  int n = 0;
  double total = 0, prepare = 0, nodes = 0, composite = 0;
  double bytes = 0;
  double imbalance_measured = 0, imbalance_cost = 0;
  double max_node_cost = 0, total_cost = 0;
  double grids_mean = 0;
  int grids_max = 0, distinct_grids = 0;
  double pixels = 0;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

std::vector<int> parse_counts(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  for (std::string t; std::getline(ss, t, ',');) {
    int v = 0;
    try {
      v = std::stoi(t);
    } catch (const std::exception&) {
      v = 0;
    }
    if (v < 1 || v > 64) throw DataError("--nodes: expected a list of counts in 1..64, got '" + s + "'");
    out.push_back(v);
  }
  return out;
}

Measured measure(int n, const BenchClusterOptions& o, const render::Scene& scene) {
  zmq::context_t ctx;
  cluster::TransportOptions t;
  t.log = [](std::string_view) {};
  cluster::Coordinator coordinator(ctx, "tcp://127.0.0.1:*", t);
  cluster::LocalNodes local;
  for (int i = 0; i < n; ++i)
    local.start(coordinator.endpoint(), "bench-" + std::to_string(i));
  cluster::SessionOptions so;
  so.decomposition = spatial::parse_decomposition_method(o.decomposition);
  cluster::Session session(coordinator, so);
  if (!session.wait_for_nodes(static_cast<std::size_t>(n), std::chrono::seconds{120}))
    throw std::runtime_error("bench cluster: only " + std::to_string(session.live_nodes()) + " of " +
                             std::to_string(n) + " nodes joined");
  cluster::FrameReport rep;
  (void)session.render(scene, &rep); // warm-up: pipelines, data set, grid uploads
  std::vector<double> total, prepare, nodes, comp, imb;
  for (int r = 0; r < o.repeats; ++r) {
    (void)session.render(scene, &rep);
    total.push_back(rep.seconds_total);
    prepare.push_back(rep.seconds_prepare);
    nodes.push_back(rep.seconds_nodes);
    comp.push_back(rep.seconds_composite);
    const double mx = *std::max_element(rep.part_seconds.begin(), rep.part_seconds.end());
    const double mean = std::accumulate(rep.part_seconds.begin(), rep.part_seconds.end(), 0.0) /
                        static_cast<double>(n); // idle nodes count, as in the cost imbalance
    imb.push_back(mean > 0 ? mx / mean : 0.0);
  }
  Measured m;
  m.n = n;
  m.total = median(total);
  m.prepare = median(prepare);
  m.nodes = median(nodes);
  m.composite = median(comp);
  m.imbalance_measured = median(imb);
  m.bytes = static_cast<double>(rep.bytes_gathered);
  m.pixels = m.bytes / 8.0;
  const auto& d = rep.decomposition;
  m.imbalance_cost = d.imbalance;
  m.total_cost = d.total_cost;
  m.max_node_cost = *std::max_element(d.node_cost.begin(), d.node_cost.end());
  m.distinct_grids = d.distinct_grids;
  for (const auto& g : d.node_grids)
    m.grids_max = std::max(m.grids_max, static_cast<int>(g.size()));
  m.grids_mean = static_cast<double>(d.grid_loads) / n;
  return m;
}

void bench_cluster(const BenchClusterOptions& o) {
  const std::vector<int> counts = parse_counts(o.nodes);
  render::Scene scene;
  scene.dataset = o.dataset;
  scene.frame.width = scene.frame.height = o.size;
  scene.frame.max_level = o.max_level;
  scene.renderer.name = "vulkan";
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::printf("bench cluster: %s, %dx%d dvr, %s, gather; %u cores here, LP_NUM_THREADS=1 per node; "
              "median of %d frames after a warm-up\n\n",
              o.dataset.c_str(), o.size, o.size, o.decomposition.c_str(), cores, o.repeats);
  std::vector<Measured> ms;
  std::printf("| nodes | frame s | prepare s | render+transfer s | composite s | bytes/frame | imbalance measured | imbalance cost | grids/node mean (max) of %s |\n",
              "distinct");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const int n : counts) {
    ms.push_back(measure(n, o, scene));
    const Measured& m = ms.back();
    std::printf("| %d | %.3f | %.3f | %.3f | %.4f | %.0f | %.2f | %.2f | %.1f (%d) of %d |\n", m.n, m.total,
                m.prepare, m.nodes, m.composite, m.bytes, m.imbalance_measured, m.imbalance_cost, m.grids_mean,
                m.grids_max, m.distinct_grids);
    std::fflush(stdout);
  }

  // Calibration: render(n) = t_fixed + t_cost · max node cost(n), from the runs with n <= cores
  // (no core sharing), least squares; t_px from the composite times; bytes(n) fitted as b1·n^(1-p).
  std::vector<const Measured*> cal;
  for (const auto& m : ms)
    if (m.n <= static_cast<int>(cores)) cal.push_back(&m);
  double t_fixed = 0, t_cost = 0;
  if (cal.size() >= 2) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (const auto* m : cal) {
      sx += m->max_node_cost;
      sy += m->nodes;
      sxx += m->max_node_cost * m->max_node_cost;
      sxy += m->max_node_cost * m->nodes;
    }
    const double k = static_cast<double>(cal.size());
    const double den = k * sxx - sx * sx;
    t_cost = den != 0 ? (k * sxy - sx * sy) / den : 0;
    t_fixed = (sy - t_cost * sx) / k;
    if (t_cost < 0 || t_fixed < 0) { // degenerate fit: all cost, no fixed part
      t_fixed = 0;
      t_cost = sy / sx;
    }
  } else if (!cal.empty()) {
    t_cost = cal[0]->nodes / cal[0]->max_node_cost;
  }
  double px_sum = 0, t_sum = 0;
  for (const auto& m : ms) {
    px_sum += m.pixels;
    t_sum += m.composite;
  }
  const double t_px = px_sum > 0 ? t_sum / px_sum : 0;
  // log(bytes per node) = log b1 - p log n
  double p = 0, b1 = ms.front().bytes / ms.front().n;
  if (ms.size() >= 2) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (const auto& m : ms) {
      const double x = std::log(m.n), y = std::log(std::max(1.0, m.bytes / m.n));
      sx += x; sy += y; sxx += x * x; sxy += x * y;
    }
    const double k = static_cast<double>(ms.size());
    const double slope = (k * sxy - sx * sy) / (k * sxx - sx * sx);
    p = -slope;
    b1 = std::exp((sy - slope * sx) / k);
  }
  std::printf("\nmodel: render = %.4f s + %.3g s/cost x max node cost; bytes/node = %.0f x n^-%.2f; "
              "composite = %.3g s/pixel\n\n", t_fixed, t_cost, b1, p, t_px);

  std::printf("check against the measured runs (this machine: %u cores shared, loopback link):\n\n", cores);
  std::printf("| nodes | measured render+transfer s | model s | measured frame s | model frame s |\n|---|---|---|---|---|\n");
  for (const auto& m : ms) {
    const double r = t_fixed + t_cost * std::max(m.max_node_cost, m.total_cost / cores);
    const double c = t_px * m.pixels;
    std::printf("| %d | %.3f | %.3f | %.3f | %.3f |\n", m.n, m.nodes, r, m.total, m.prepare + r + c);
  }

  // Predictions: max node cost from real decompositions of this tree for n nodes.
  const amr::Hierarchy h = io::open_dataset(o.dataset);
  const render::ResolvedFrame rf = render::resolve(render::frame_of(scene, h), h);
  const spatial::KdTree tree = spatial::KdTree::build(h, rf.max_level);
  const render::Camera& cam = *rf.desc.camera;
  const spatial::Viewpoint view = cam.projection == render::Projection::Perspective
                                      ? spatial::Viewpoint::eye(cam.eye)
                                      : spatial::Viewpoint::direction(render::CameraFrame(cam, o.size, o.size).forward());
  const double links[] = {100e6 / 8, 10e9 / 8, 100e9 / 8};
  std::printf("\npredicted frame time, one GPU per node, gather (render / transfer / composite at 10 Gbit/s):\n\n");
  std::printf("| nodes | imbalance | render s | 100 Mbit/s | 10 Gbit/s | 100 Gbit/s | split at 10 Gbit/s |\n|---|---|---|---|---|---|---|\n");
  for (const int n : {1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024}) {
    const spatial::Decomposition d = spatial::decompose(tree, spatial::parse_decomposition_method(o.decomposition), n, view);
    const double maxc = *std::max_element(d.node_cost.begin(), d.node_cost.end());
    const double render_s = t_fixed + t_cost * maxc;
    int busy = 0;
    for (const auto& np : d.node_patches)
      busy += np.empty() ? 0 : 1;
    const double bytes = busy * b1 * std::pow(static_cast<double>(busy), -p);
    const double comp = t_px * bytes / 8.0;
    std::printf("| %d | %.2f | %.4f |", n, d.imbalance, render_s);
    double tr10 = 0;
    for (const double link : links) {
      const double tr = bytes / link + busy * 50e-6;
      if (link == links[1]) tr10 = tr;
      std::printf(" %.4f |", render_s + tr + comp);
    }
    std::printf(" %.4f / %.4f / %.4f |\n", render_s, tr10, comp);
  }
  std::printf("\n(%zu patches in the kd-tree: beyond that many nodes, nodes sit idle.)\n", tree.patches().size());
}

} // namespace

void add_bench_cluster_command(CLI::App& bench) {
  auto o = std::make_shared<BenchClusterOptions>();
  auto* cmd = bench.add_subcommand("cluster", "Cluster frames on 1..8 local nodes, and a model for 16..1024 nodes");
  cmd->add_option("--dataset", o->dataset, "data set")->capture_default_str();
  cmd->add_option("--size", o->size, "image size N (NxN)")->capture_default_str()->check(CLI::Range(16, 4096));
  cmd->add_option("--max-level", o->max_level, "finest level used (default: all)");
  cmd->add_option("--nodes", o->nodes, "node counts, comma-separated")->capture_default_str();
  cmd->add_option("--repeats", o->repeats, "timed frames per node count (median)")->capture_default_str()->check(CLI::Range(1, 100));
  cmd->add_option("--decomposition", o->decomposition, "cost-range or domain-block")->capture_default_str();
  cmd->callback([o] { bench_cluster(*o); });
}

} // namespace amrvr::app
