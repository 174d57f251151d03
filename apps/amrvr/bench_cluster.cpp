// amrvr bench cluster: frames on 1, 2, 4, 8 local render nodes (`amrvr node` processes,
// LP_NUM_THREADS=1 each) with every compositing strategy: gather at the coordinator, and the tree,
// binary swap and radix-k run between the nodes over their peer sockets. Per node count and
// strategy: frame time split into prepare (kd-tree, decomposition), render (the slowest node, as
// it measured), exchange (the slowest node's rounds, waiting for peers included) and composite at
// the coordinator; pixel bytes node to node and to the coordinator; load imbalance measured
// (slowest part / mean part) and estimated (cost); grids loaded per node. Then a model for
// 16..1024 nodes on 100 Mbit/s, 10 and 100 Gbit/s links, checked against the measured runs.
//
// The model (one GPU per node):
//   frame(n)   = prepare + overhead + render(n) + comm(n) + composite(n)
//   render(n)  = t_fixed + t_cost · max node cost(n)   max node cost from the real decomposition
//                                                      of this kd-tree for n nodes
//   gather:    comm = bytes(n) / link + n · 50 µs,  composite = t_px · bytes(n) / 8
//              bytes(n) = n · b₁ · n^(−p): partial-image bytes per node fitted to the runs
//   tree/swap/radix-k: per round of the schedule (compositor.hpp, the same one the nodes run),
//              the busiest receiver's bytes in: c(n) · in / link + 50 µs + t_px · c(n) · in / 8
//              (it blends what it received), then the final pieces (c(n) · a screen at most) to
//              the coordinator; c(n) = c₁ · n^(−q), the fraction of the screen-sized pieces the
//              cropped partial images really fill, fitted per strategy to the measured bytes
//   overhead:  the per-frame cost outside the nodes' renders and the pixels (WORK out, messages,
//              wake-ups): the median of what the measured runs leave after their prepare, their
//              nodes' measured render and the pixel terms above, per strategy kind (gather,
//              between nodes)
// render(n)'s t_fixed is the per-node, per-frame cost that no decomposition divides: scene
// parsing, frame resolution, reading back and trimming a full-screen image. A model without it
// (render = t_cost · max node cost) predicts frames that shrink with n far faster than they do.
// t_fixed and t_cost come from the render times the nodes measured: the 1-node run gives
// t_fixed + t_cost · total cost, and t_fixed together with the cores this machine really gave
// the nodes (it is shared, and n nodes here share its cores) comes from a least-squares fit of
//   render_here(n) = max(t_fixed + t_cost · max node cost(n), (busy · t_fixed + t_cost · total
//                    cost) / cores_here)
// over all runs; t_px from the coordinator's composite times; the check takes the loopback link
// as free. The model knows nothing of what 16..1024 GPUs would contend for (file system, NIC
// queueing); for gather it is a lower bound, since the coordinator's link and compositing limit
// it once n grows.
//
// Last, the failure-detection tables (bench_cluster_failure.cpp): a dead node's cost to a frame
// per heartbeat setting and a frozen node's frame ending at its deadline; `--failure-only` prints
// just those (quick, no GPU).
#include "bench_cluster_failure.hpp"
#include "bench_stats.hpp"
#include "cluster_cli.hpp"
#include "option_parsing.hpp"

#include "cluster/local_nodes.hpp"
#include "core/error.hpp"
#include "io/dataset.hpp"
#include "spatial/decomposition.hpp"
#include "spatial/kd_tree.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <sstream>
#include <thread>
#include <tuple>

namespace amrvr::app {
namespace {

struct BenchClusterOptions {
  std::string dataset = "preset:bubble";
  int size = 256;
  int max_level = -1;
  std::string nodes = "1,2,4,8";
  int repeats = 3;
  std::string decomposition = "cost-range";
  std::string compositing = "gather,tree,swap,radix-k";
  bool failure_only = false;
};

struct Measured {
  int n = 0;
  cluster::Strategy strategy = cluster::Strategy::Gather;
  double total = 0, prepare = 0, nodes = 0, composite = 0, render = 0, exchange = 0;
  double bytes = 0;          // to the coordinator
  double bytes_exchange = 0; // node to node
  double imbalance_measured = 0, imbalance_cost = 0;
  double max_node_cost = 0, total_cost = 0;
  double grids_mean = 0;
  int grids_max = 0, distinct_grids = 0, busy = 0, attempts = 0;
  double pixels = 0;
};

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
    if (v < 1 || v > 64)
      throw DataError("--nodes: expected a list of counts in 1..64, got '" + s + "'");
    out.push_back(v);
  }
  return out;
}

std::vector<cluster::Strategy> parse_strategies(const std::string& s) {
  std::vector<cluster::Strategy> out;
  std::stringstream ss(s);
  for (std::string t; std::getline(ss, t, ',');)
    out.push_back(cluster::parse_strategy(t));
  if (out.empty())
    throw DataError("--compositing: expected a comma-separated list, got '" + s + "'");
  return out;
}

// Sum over the schedule's rounds of the busiest receiver's bytes in (float16, whole regions).
double schedule_critical_bytes(cluster::Strategy s, int n, const cluster::Rect& screen,
                               int* rounds) {
  const cluster::Schedule sch = cluster::exchange_schedule(s, n, screen);
  double sum = 0;
  for (const auto& r : sch.rounds) {
    std::vector<double> in(static_cast<std::size_t>(n), 0.0);
    for (const auto& t : r.transfers)
      in[static_cast<std::size_t>(t.to)] += static_cast<double>(t.region.area()) * 8.0;
    sum += *std::max_element(in.begin(), in.end());
  }
  if (rounds != nullptr) *rounds = static_cast<int>(sch.rounds.size());
  return sum;
}
double schedule_total_bytes(cluster::Strategy s, int n, const cluster::Rect& screen) {
  const cluster::Schedule sch = cluster::exchange_schedule(s, n, screen);
  double sum = 0;
  for (const auto& r : sch.rounds)
    for (const auto& t : r.transfers)
      sum += static_cast<double>(t.region.area()) * 8.0;
  return sum;
}

std::vector<Measured> measure(int n, const BenchClusterOptions& o, const render::Scene& scene,
                              const std::vector<cluster::Strategy>& strategies) {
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
    throw std::runtime_error("bench cluster: only " + std::to_string(session.live_nodes()) +
                             " of " + std::to_string(n) + " nodes joined");
  std::vector<Measured> out;
  for (const auto strategy : strategies) {
    if (n == 1 && strategy != cluster::Strategy::Gather) continue; // nothing to exchange
    so.compositing = strategy;
    session.set_options(so);
    cluster::FrameReport rep;
    (void)session.render(scene, &rep); // warm-up: pipelines, data set, grid uploads, sockets
    std::vector<double> total, prepare, nodes, comp, render_s, exch, imb, bx;
    int attempts = 0;
    for (int r = 0; r < o.repeats; ++r) {
      (void)session.render(scene, &rep);
      attempts = std::max(attempts, rep.attempts);
      total.push_back(rep.seconds_total);
      prepare.push_back(rep.seconds_prepare);
      nodes.push_back(rep.seconds_nodes);
      comp.push_back(rep.seconds_composite);
      render_s.push_back(rep.seconds_render_max);
      exch.push_back(rep.seconds_exchange);
      bx.push_back(static_cast<double>(rep.bytes_exchange));
      const double mx = *std::max_element(rep.part_seconds.begin(), rep.part_seconds.end());
      const double mean = std::accumulate(rep.part_seconds.begin(), rep.part_seconds.end(), 0.0) /
                          static_cast<double>(n); // idle nodes count, as in the cost imbalance
      imb.push_back(mean > 0 ? mx / mean : 0.0);
    }
    Measured m;
    m.n = n;
    m.strategy = strategy;
    m.attempts = attempts;
    m.total = median(total);
    m.prepare = median(prepare);
    m.nodes = median(nodes);
    m.composite = median(comp);
    m.render = median(render_s);
    m.exchange = median(exch);
    m.bytes_exchange = median(bx);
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
    for (const auto& np : d.node_patches)
      m.busy += np.empty() ? 0 : 1;
    m.grids_mean = static_cast<double>(d.grid_loads) / n;
    out.push_back(m);
  }
  return out;
}

// log y = log a - p log x, least squares; (a, p). One point: p = 0.
std::pair<double, double> power_fit(const std::vector<std::pair<double, double>>& xy) {
  if (xy.empty()) return {0.0, 0.0};
  if (xy.size() == 1) return {xy[0].second, 0.0};
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [x, y] : xy) {
    const double lx = std::log(x), ly = std::log(std::max(1e-12, y));
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  const double k = static_cast<double>(xy.size());
  const double den = k * sxx - sx * sx;
  const double slope = den != 0 ? (k * sxy - sx * sy) / den : 0.0;
  return {std::exp((sy - slope * sx) / k), -slope};
}

struct Model {
  double t_fixed = 0, t_cost = 0, t_px = 0;
  double b1 = 0, p = 0;                                       // gather bytes per node
  std::map<cluster::Strategy, std::pair<double, double>> cov; // coverage c1, q per strategy
  double overhead_gather = 0, overhead_exchange = 0;
  static constexpr double kLatency = 50e-6;

  double coverage(cluster::Strategy s, int n) const {
    const auto it = cov.find(s);
    if (it == cov.end()) return 1.0;
    return std::min(1.0, it->second.first * std::pow(static_cast<double>(n), -it->second.second));
  }
  // Communication and compositing after the render, on a link of `link` bytes/s (0: free).
  double comm(cluster::Strategy s, int busy, const cluster::Rect& screen, double link) const {
    const double screen_bytes = static_cast<double>(screen.area()) * 8.0;
    if (s == cluster::Strategy::Gather || busy <= 1) {
      const double bytes = busy * b1 * std::pow(static_cast<double>(busy), -p);
      return (link > 0 ? bytes / link + busy * kLatency : 0.0) + t_px * bytes / 8.0;
    }
    int rounds = 0;
    const double crit = coverage(s, busy) * schedule_critical_bytes(s, busy, screen, &rounds);
    const double fin = std::min(screen_bytes, coverage(s, busy) * screen_bytes);
    double t = t_px * crit / 8.0 + t_px * fin / 8.0;
    if (link > 0) t += crit / link + rounds * kLatency + fin / link + busy * kLatency;
    return t;
  }
  double render(double max_cost) const { return t_fixed + t_cost * max_cost; }
  double cores_here = 1.0; // the cores the node processes got here (fitted: a shared machine)
  double render_here(const Measured& m) const {
    return std::max(render(m.max_node_cost),
                    (m.busy * t_fixed + t_cost * m.total_cost) / cores_here);
  }
  double overhead(cluster::Strategy s) const {
    return s == cluster::Strategy::Gather ? overhead_gather : overhead_exchange;
  }
};

void bench_cluster(const BenchClusterOptions& o) {
  const std::vector<int> counts = parse_counts(o.nodes);
  const std::vector<cluster::Strategy> strategies = parse_strategies(o.compositing);
  render::Scene scene;
  scene.dataset = o.dataset;
  scene.frame.width = scene.frame.height = o.size;
  scene.frame.max_level = o.max_level;
  scene.renderer.name = render::RendererKind::Vulkan;
  const cluster::Rect screen{0, 0, o.size, o.size};
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::printf("bench cluster: %s, %dx%d dvr, %s; %u cores here, LP_NUM_THREADS=1 per node; "
              "median of %d frames after a warm-up\n\n",
              o.dataset.c_str(), o.size, o.size, o.decomposition.c_str(), cores, o.repeats);
  std::vector<Measured> ms;
  std::printf("| nodes | compositing | frame s | prepare s | render s (slowest node) | after the "
              "last render s | "
              "exchange s (slowest node) | composite s | bytes node to node | bytes to coordinator "
              "| imbalance measured | imbalance cost | "
              "grids/node mean (max) of distinct |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const int n : counts) {
    for (const Measured& m : measure(n, o, scene, strategies)) {
      ms.push_back(m);
      std::printf("| %d | %s%s | %.3f | %.3f | %.3f | %.3f | %.3f | %.4f | %.0f | %.0f | %.2f | "
                  "%.2f | %.1f (%d) of %d |\n",
                  m.n, cluster::to_string(m.strategy).c_str(), m.attempts > 1 ? " (rerun)" : "",
                  m.total, m.prepare, m.render, std::max(0.0, m.nodes - m.render), m.exchange,
                  m.composite, m.bytes_exchange, m.bytes, m.imbalance_measured, m.imbalance_cost,
                  m.grids_mean, m.grids_max, m.distinct_grids);
      std::fflush(stdout);
    }
  }

  // Calibration of render(n) = t_fixed + t_cost · max node cost(n) from the render times the nodes
  // measured. The 1-node run gives t_fixed + t_cost · total cost; t_fixed (the per-node, per-frame
  // part: scene parsing, frame resolution, read-back and trimming of a full-screen image) and the
  // cores this shared machine really gave the nodes come from a least-squares grid search over all
  // runs of render_here(n) = max(render(n), (busy · t_fixed + t_cost · total cost) / cores).
  Model model;
  const Measured* one = nullptr;
  for (const auto& m : ms)
    if (m.n == 1 || (one == nullptr && m.busy == 1)) one = &m;
  if (one == nullptr) one = &ms.front(); // no 1-node run: its render stands in for the total
  const double t1 = one->render * one->total_cost / std::max(1e-12, one->max_node_cost);
  double best = -1;
  for (int i = 0; i <= 200; ++i) {
    const double t_fixed = t1 * i / 400.0; // up to half of the 1-node render
    const double t_cost = (t1 - t_fixed) / one->total_cost;
    for (int j = 0; j <= 40; ++j) {
      const double c = 1.0 + (static_cast<double>(cores) - 1.0) * j / 40.0;
      double err = 0;
      for (const auto& m : ms) {
        const double r = std::max(t_fixed + t_cost * m.max_node_cost,
                                  (m.busy * t_fixed + t_cost * m.total_cost) / c);
        err += std::pow((r - m.render) / m.render, 2);
      }
      if (best < 0 || err < best) {
        best = err;
        model.t_fixed = t_fixed;
        model.t_cost = t_cost;
        model.cores_here = c;
      }
    }
  }
  double px_sum = 0, t_sum = 0;
  std::vector<std::pair<double, double>> gather_bytes;
  std::map<cluster::Strategy, std::vector<std::pair<double, double>>> cover;
  for (const auto& m : ms) {
    if (m.strategy == cluster::Strategy::Gather) {
      px_sum += m.pixels;
      t_sum += m.composite;
      gather_bytes.emplace_back(m.busy, std::max(1.0, m.bytes / m.busy));
    } else if (m.busy >= 2) {
      cover[m.strategy].emplace_back(m.busy, m.bytes_exchange /
                                                 schedule_total_bytes(m.strategy, m.busy, screen));
    }
  }
  model.t_px = px_sum > 0 ? t_sum / px_sum : 0;
  std::tie(model.b1, model.p) = power_fit(gather_bytes);
  for (const auto& [s, xy] : cover)
    model.cov[s] = power_fit(xy);
  // The overhead: what the runs leave after prepare, render and pixels (loopback: link free).
  std::vector<double> left_gather, left_exchange;
  for (const auto& m : ms) {
    // The nodes' measured render, not the model's: the overhead must not absorb the render misfit.
    const double left =
        m.total - m.prepare - m.render - model.comm(m.strategy, m.busy, screen, 0.0);
    (m.strategy == cluster::Strategy::Gather || m.busy <= 1 ? left_gather : left_exchange)
        .push_back(left);
  }
  model.overhead_gather = std::max(0.0, median(left_gather));
  model.overhead_exchange =
      left_exchange.empty() ? model.overhead_gather : std::max(0.0, median(left_exchange));
  std::printf("\nmodel: render = %.4f s + %.3g s/cost x max node cost (here: %.2f of %u cores); "
              "gather bytes/node = "
              "%.0f x n^-%.2f; composite = %.3g s/pixel; overhead per frame %.3f s (gather), %.3f "
              "s (between nodes)",
              model.t_fixed, model.t_cost, model.cores_here, cores, model.b1, model.p, model.t_px,
              model.overhead_gather, model.overhead_exchange);
  for (const auto& [s, c] : model.cov)
    std::printf("; %s coverage %.2f x n^%.2f", cluster::to_string(s).c_str(), c.first, -c.second);
  std::printf("\n\n");

  std::printf("check against the measured runs (this machine: %u cores shared by the nodes, "
              "loopback link):\n\n",
              cores);
  std::printf("| nodes | compositing | measured render s | model render s | measured frame s | "
              "model frame s | model - measured |\n"
              "|---|---|---|---|---|---|---|\n");
  for (const auto& m : ms) {
    const double r = model.render_here(m);
    const double f = m.prepare +
                     model.overhead(m.busy <= 1 ? cluster::Strategy::Gather : m.strategy) + r +
                     model.comm(m.strategy, m.busy, screen, 0.0);
    std::printf("| %d | %s | %.3f | %.3f | %.3f | %.3f | %+.0f%% |\n", m.n,
                cluster::to_string(m.strategy).c_str(), m.render, r, m.total, f,
                m.total > 0 ? 100.0 * (f - m.total) / m.total : 0.0);
  }

  // Predictions: max node cost from real decompositions of this tree for n nodes.
  const amr::Hierarchy h = io::open_dataset(o.dataset);
  const render::ResolvedFrame rf = render::resolve(render::frame_of(scene, h), h);
  const spatial::KdTree tree = spatial::KdTree::build(h, rf.max_level);
  const render::Camera& cam = *rf.desc.camera;
  const spatial::Viewpoint view =
      cam.projection == render::Projection::Perspective
          ? spatial::Viewpoint::eye(cam.eye)
          : spatial::Viewpoint::direction(render::CameraFrame(cam, o.size, o.size).forward());
  const double prepare = ms.empty() ? 0.0 : ms.back().prepare;
  const std::pair<const char*, double> links[] = {
      {"100 Mbit/s", 100e6 / 8}, {"10 Gbit/s", 10e9 / 8}, {"100 Gbit/s", 100e9 / 8}};
  for (const auto& [name, link] : links) {
    std::printf(
        "\npredicted frame time s, one GPU per node, %s links:\n\n| nodes | imbalance | render s |",
        name);
    for (const auto s : strategies)
      std::printf(" %s |", cluster::to_string(s).c_str());
    std::printf("\n|---|---|---|");
    for (std::size_t i = 0; i < strategies.size(); ++i)
      std::printf("---|");
    std::printf("\n");
    for (const int n : {1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024}) {
      const spatial::Decomposition d =
          spatial::decompose(tree, spatial::parse_decomposition_method(o.decomposition), n, view);
      const double maxc = *std::max_element(d.node_cost.begin(), d.node_cost.end());
      const double render_s = model.render(maxc);
      int busy = 0;
      for (const auto& np : d.node_patches)
        busy += np.empty() ? 0 : 1;
      std::printf("| %d | %.2f | %.4f |", n, d.imbalance, render_s);
      for (const auto s : strategies)
        std::printf(" %.4f |", prepare + model.overhead(busy <= 1 ? cluster::Strategy::Gather : s) +
                                   render_s + model.comm(s, busy, screen, link));
      std::printf("\n");
    }
  }
  std::printf("\n(%zu patches in the kd-tree: beyond that many nodes, nodes sit idle.)\n\n",
              tree.patches().size());
  bench_cluster_failure(o.repeats);
}

} // namespace

void add_bench_cluster_command(CLI::App& bench) {
  auto o = std::make_shared<BenchClusterOptions>();
  auto* cmd = bench.add_subcommand(
      "cluster", "Cluster frames on 1..8 local nodes, and a model for 16..1024 nodes");
  cmd->add_option("--dataset", o->dataset, kDatasetHelp)->capture_default_str();
  auto format = std::make_shared<std::string>();
  add_format_option(*cmd, *format);
  cmd->add_option("--size", o->size, "image size N (NxN)")
      ->capture_default_str()
      ->check(CLI::Range(16, 4096));
  cmd->add_option("--max-level", o->max_level, "finest level used (default: all)");
  cmd->add_option("--nodes", o->nodes, "node counts, comma-separated")->capture_default_str();
  cmd->add_option("--repeats", o->repeats, "timed frames per node count (median)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--decomposition", o->decomposition, "cost-range or domain-block")
      ->capture_default_str();
  cmd->add_option("--compositing", o->compositing, "strategies to measure, comma-separated")
      ->capture_default_str();
  cmd->add_flag("--failure-only", o->failure_only,
                "only the failure-detection tables (node threads in this process, no GPU)");
  cmd->callback([o, format] {
    o->dataset = dataset_spec(o->dataset, *format);
    if (o->failure_only)
      bench_cluster_failure(o->repeats);
    else
      bench_cluster(*o);
  });
}

} // namespace amrvr::app
