// Registration time per pair: node-match-based (ground-truth object matches) vs the full-cloud
// baseline, side by side on the same synthetic pair, with accuracy and the ratio of times.
// `--memory node|full` instead runs one registration and prints the process's peak resident set
// (getrusage ru_maxrss) before and after, for a dedicated measurement. docs/geometry.md records
// the figures and the command.
//
// Usage: geometry_registration_bench [--pairs N] [--repeats R] [--memory node|full]
//                                    [--threads T] [--estimator own|pcl] [--no-icp]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include "benchmarks/geometry/realistic_pair.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/registration.h"
#include "tests/support/synthetic_scenes.h"

namespace sgalign {
namespace {

struct Options {
  int pairs = 5;
  int repeats = 3;
  std::string memory;  // "", "node" or "full"
  int threads = 1;
  RobustEstimator estimator = RobustEstimator::kRansac;
  bool icp = true;
};

long PeakRssKb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2);
}

int Run(const Options& opt) {
  RegistrationConfig cfg;
  cfg.features.threads = opt.threads;
  cfg.estimator = opt.estimator;
  cfg.refine_icp = opt.icp;

  if (!opt.memory.empty()) {
    const SyntheticPair pair = RealisticPair(1);
    const long before = PeakRssKb();
    bool ok = false;
    if (opt.memory == "node") {
      const auto r = RegisterFromObjectMatches(pair.source, pair.reference, pair.anchors, cfg);
      ok = r.ok() && r->success;
    } else {
      const auto r = RegisterFullClouds(pair.source_cloud, pair.reference_cloud, cfg);
      ok = r.ok() && r->success;
    }
    const long after = PeakRssKb();
    std::printf("memory %s: peak RSS before registration %ld KiB, after %ld KiB, increase %ld KiB (success=%d)\n",
                opt.memory.c_str(), before, after, after - before, ok ? 1 : 0);
    return 0;
  }

  std::printf("pair  src_pts  ref_pts  src_obj  anchors | node_ms  node_RRE  node_RTEcm  node_inl/corr | full_ms  full_RRE  full_RTEcm  full_inl/corr | full/node\n");
  std::vector<double> ratios;
  std::vector<double> node_all;
  std::vector<double> full_all;
  int node_ok = 0;
  int full_ok = 0;
  for (int p = 0; p < opt.pairs; ++p) {
    const SyntheticPair pair = RealisticPair(static_cast<std::uint64_t>(p + 1));
    std::vector<double> node_ms;
    std::vector<double> full_ms;
    RegistrationResult node;
    RegistrationResult full;
    for (int r = 0; r < opt.repeats; ++r) {
      // Alternate the two methods so that load from other processes hits both alike.
      auto t0 = std::chrono::steady_clock::now();
      node = *RegisterFromObjectMatches(pair.source, pair.reference, pair.anchors, cfg);
      auto t1 = std::chrono::steady_clock::now();
      full = *RegisterFullClouds(pair.source_cloud, pair.reference_cloud, cfg);
      auto t2 = std::chrono::steady_clock::now();
      node_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      full_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    }
    const double nm = Median(node_ms);
    const double fm = Median(full_ms);
    node_all.push_back(nm);
    full_all.push_back(fm);
    ratios.push_back(fm / nm);
    const auto rre = [&](const RegistrationResult& x) { return x.success ? RelativeRotationErrorDeg(x.transform, pair.gt) : -1.0; };
    const auto rte = [&](const RegistrationResult& x) { return x.success ? RelativeTranslationErrorCm(x.transform, pair.gt) : -1.0; };
    const auto good = [&](const RegistrationResult& x) {
      return x.success && GroundTruthRmse(pair.overlap_source_points, x.transform, pair.gt) < kRegistrationRecallRmse;
    };
    node_ok += good(node) ? 1 : 0;
    full_ok += good(full) ? 1 : 0;
    std::printf("%4d  %7zu  %7zu  %7zu  %7zu | %7.1f  %8.3f  %10.2f  %6d/%-6d | %7.1f  %8.3f  %10.2f  %6d/%-6d | %6.2f\n", p + 1,
                pair.source_cloud.size(), pair.reference_cloud.size(), pair.source.objects.size(),
                pair.anchors.size(), nm, rre(node), rte(node), node.inliers, node.correspondences, fm,
                rre(full), rte(full), full.inliers, full.correspondences, fm / nm);
  }
  std::printf("median per pair: node %.1f ms, full %.1f ms; median ratio full/node %.2f; registered (RMSE < 0.2 m): node %d/%d, full %d/%d\n",
              Median(node_all), Median(full_all), Median(ratios), node_ok, opt.pairs, full_ok, opt.pairs);
  return 0;
}

}  // namespace
}  // namespace sgalign

int main(int argc, char** argv) {
  sgalign::Options opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--pairs") {
      opt.pairs = std::stoi(next());
    } else if (a == "--repeats") {
      opt.repeats = std::stoi(next());
    } else if (a == "--memory") {
      opt.memory = next();
      if (opt.memory != "node" && opt.memory != "full") {
        std::fprintf(stderr, "--memory takes node or full\n");
        return 2;
      }
    } else if (a == "--threads") {
      opt.threads = std::stoi(next());
    } else if (a == "--estimator") {
      const std::string e = next();
      opt.estimator = e == "pcl" ? sgalign::RobustEstimator::kPclRansac : sgalign::RobustEstimator::kRansac;
    } else if (a == "--no-icp") {
      opt.icp = false;
    } else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  return sgalign::Run(opt);
}
