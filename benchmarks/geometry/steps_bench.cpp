// The registration's steps measured on their own:
//   --ransac   this module's RANSAC vs PCL's RANSAC on the same correspondences: synthetic sets
//              with a known inlier fraction, then the pooled FPFH correspondences of the
//              realistic pairs (node-match-based and full-cloud, shared and resampled points).
//   --threads  FPFH (with normals) on one thread (PCL's serial classes) vs two (the OpenMP
//              classes), on a whole sub-scene and on its objects one by one.
//   --dataset  on the first N overlapping pairs of a generated benchmark's test split (same
//              frame), each step of both registrations timed on its own: descriptors, feature
//              matching, robust fit (own and PCL's), ICP; node matches = the ground-truth ones;
//              then, on the first pair's whole clouds, mutual-NN matching by brute force (GEMM)
//              vs a 33-d kd-tree.
// Times are process CPU time and wall time, in milliseconds. docs/geometry.md records the output.
//
// Usage: geometry_steps_bench --ransac [--trials N] | --threads [--repeats R]
//                             | --dataset DIR [--pairs N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "benchmarks/geometry/realistic_pair.h"
#include "sgalign/dataset/benchmark_dataset.h"
#include "sgalign/geometry/feature_matching.h"
#include "sgalign/geometry/icp.h"
#include "sgalign/geometry/local_features.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/rigid_transform.h"
#include "sgalign/geometry/registration.h"
#include "sgalign/geometry/robust_fit.h"

namespace sgalign {
namespace {

double WallMs(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<PointCorrespondence> SyntheticSet(const Eigen::Matrix4f& gt, int n, double inlier_fraction,
                                              SyntheticRng& rng) {
  std::vector<PointCorrespondence> c;
  const int inliers = static_cast<int>(n * inlier_fraction);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f p(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(0, 2.5F));
    Eigen::Vector3f q = TransformPoint(gt, p) + Eigen::Vector3f(rng.Normal(0.008F), rng.Normal(0.008F), rng.Normal(0.008F));
    if (i >= inliers) q = TransformPoint(gt, Eigen::Vector3f(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(0, 2.5F)));
    c.push_back({p, q, 1.F});
  }
  return c;
}

struct Tally {
  int runs = 0, good = 0;
  double cpu = 0, wall = 0, rre = 0, rte = 0;
  void Add(const RigidFit& f, const Eigen::Matrix4f& gt, double cpu_ms, double wall_ms) {
    ++runs;
    cpu += cpu_ms;
    wall += wall_ms;
    const double e_r = RelativeRotationErrorDeg(f.transform, gt);
    const double e_t = RelativeTranslationErrorCm(f.transform, gt);
    if (f.success && e_r < 2.0 && e_t < 5.0) {
      ++good;
      rre += e_r;
      rte += e_t;
    }
  }
  void Print(const char* name) const {
    std::printf("  %-5s correct %3d/%-3d  mean RRE %6.3f deg  RTE %6.2f cm (correct runs)  cpu %8.1f ms  wall %8.1f ms (mean)\n",
                name, good, runs, good ? rre / good : -1.0, good ? rte / good : -1.0, cpu / runs, wall / runs);
  }
};

void Compare(const std::vector<PointCorrespondence>& c, const Eigen::Matrix4f& gt, Tally& own, Tally& pcl) {
  const RansacConfig cfg;
  double c0 = ProcessCpuMs();
  auto w0 = std::chrono::steady_clock::now();
  const RigidFit a = FitRigidRansac(c, cfg);
  own.Add(a, gt, ProcessCpuMs() - c0, WallMs(w0));
  c0 = ProcessCpuMs();
  w0 = std::chrono::steady_clock::now();
  const RigidFit b = FitRigidPclRansac(c, cfg);
  pcl.Add(b, gt, ProcessCpuMs() - c0, WallMs(w0));
}

int RansacMain(int trials) {
  std::printf("Synthetic: 2000 correspondences in a 6 m x 6 m x 2.5 m box, 8 mm noise on inliers; correct = RRE < 2 deg and RTE < 5 cm\n");
  for (double w : {0.5, 0.2, 0.1, 0.05, 0.03}) {
    Tally own;
    Tally pcl;
    SyntheticRng rng(static_cast<std::uint64_t>(w * 1000) + 1);
    for (int t = 0; t < trials; ++t) {
      const Eigen::Matrix4f gt = RandomRigidTransform(rng, 3.F);
      Compare(SyntheticSet(gt, 2000, w, rng), gt, own, pcl);
    }
    std::printf("inlier fraction %.2f:\n", w);
    own.Print("own");
    pcl.Print("pcl");
  }
  const FeatureConfig fc;
  const FeatureMatchConfig mc;
  for (bool resampled : {false, true}) {
    Tally own_node, pcl_node, own_full, pcl_full;
    double ir_node = 0, ir_full = 0;
    const int pairs = std::max(1, trials / 4);
    for (int p = 0; p < pairs; ++p) {
      const SyntheticPair pair = RealisticPair(static_cast<std::uint64_t>(p + 1), resampled);
      std::vector<PointCorrespondence> pooled;
      for (const auto& [s, r] : pair.anchors) {
        const auto fs = ComputeFpfhFeatures(pair.source.FindObject(s)->points.xyz, fc);
        const auto fr = ComputeFpfhFeatures(pair.reference.FindObject(r)->points.xyz, fc);
        const auto c = MatchFeatures(fs, fr, mc);
        pooled.insert(pooled.end(), c.begin(), c.end());
      }
      const auto full = MatchFeatures(ComputeFpfhFeatures(pair.source_cloud.xyz, fc),
                                      ComputeFpfhFeatures(pair.reference_cloud.xyz, fc), mc);
      ir_node += InlierRatio(pooled, pair.gt, 0.03);
      ir_full += InlierRatio(full, pair.gt, 0.03);
      Compare(pooled, pair.gt, own_node, pcl_node);
      Compare(full, pair.gt, own_full, pcl_full);
    }
    std::printf("Realistic pairs (%s points), %d pairs; correspondences from FPFH + mutual NN:\n",
                resampled ? "resampled" : "shared", pairs);
    std::printf(" node matches (mean inlier ratio at 3 cm %.3f):\n", ir_node / pairs);
    own_node.Print("own");
    pcl_node.Print("pcl");
    std::printf(" full clouds (mean inlier ratio at 3 cm %.3f):\n", ir_full / pairs);
    own_full.Print("own");
    pcl_full.Print("pcl");
  }
  return 0;
}

int ThreadsMain(int repeats) {
  const SyntheticPair pair = RealisticPair(1);
  for (int threads : {1, 2}) {
    FeatureConfig fc;
    fc.threads = threads;
    double cpu_full = 0, wall_full = 0, cpu_obj = 0, wall_obj = 0;
    std::size_t kept = 0;
    for (int r = 0; r < repeats; ++r) {
      double c0 = ProcessCpuMs();
      auto w0 = std::chrono::steady_clock::now();
      kept = ComputeFpfhFeatures(pair.source_cloud.xyz, fc).size();
      cpu_full += ProcessCpuMs() - c0;
      wall_full += WallMs(w0);
      c0 = ProcessCpuMs();
      w0 = std::chrono::steady_clock::now();
      for (const auto& o : pair.source.objects) ComputeFpfhFeatures(o.points.xyz, fc);
      cpu_obj += ProcessCpuMs() - c0;
      wall_obj += WallMs(w0);
    }
    std::printf("threads %d: whole sub-scene (%zu points, %zu keypoints) wall %7.1f ms cpu %7.1f ms | %zu objects one by one wall %7.1f ms cpu %7.1f ms (mean of %d)\n",
                threads, pair.source_cloud.size(), kept, wall_full / repeats, cpu_full / repeats,
                pair.source.objects.size(), wall_obj / repeats, cpu_obj / repeats, repeats);
  }
  return 0;
}

// One registration split into its steps; times in ms of process CPU.
struct StepTimes {
  double features = 0, matching = 0, fit_own = 0, fit_pcl = 0, icp = 0;
  std::size_t points = 0, keypoints = 0, correspondences = 0;
  double inlier_ratio = 0;  // at the RANSAC threshold, under the truth (identity)
  int own_inliers = 0, pcl_inliers = 0;
};

template <typename Fn>
double CpuMs(Fn&& fn) {
  const double c0 = ProcessCpuMs();
  fn();
  return ProcessCpuMs() - c0;
}

void TimeFitAndIcp(const std::vector<PointCorrespondence>& c, std::span<const Eigen::Vector3f> src,
                   std::span<const Eigen::Vector3f> ref, StepTimes& t) {
  const RansacConfig rc;
  RigidFit own;
  RigidFit pcl;
  t.fit_own = CpuMs([&] { own = FitRigidRansac(c, rc); });
  t.fit_pcl = CpuMs([&] { pcl = FitRigidPclRansac(c, rc); });
  t.own_inliers = static_cast<int>(own.inliers.size());
  t.pcl_inliers = static_cast<int>(pcl.inliers.size());
  t.correspondences = c.size();
  t.inlier_ratio = InlierRatio(c, Eigen::Matrix4f::Identity(), rc.inlier_threshold);
  t.icp = CpuMs([&] { RefinePointToPlane(src, ref, own.transform, IcpConfig{}); });
}

int DatasetMain(const std::string& root, int pairs) {
  auto split = LoadBenchmarkSplit(root, "test");
  if (!split.ok()) {
    std::fprintf(stderr, "%s\n", split.status().ToString().c_str());
    return 1;
  }
  const FeatureConfig fc;
  const FeatureMatchConfig mc;
  std::printf("pair | method | points keypoints corr IR@3cm | features matching fit(own) fit(pcl) icp (ms cpu) | inliers own/pcl\n");
  const int n = std::min<int>(pairs, static_cast<int>(split->pairs.size()));
  StepTimes sum_node, sum_full;
  for (int p = 0; p < n; ++p) {
    const SubscenePair& pair = split->pairs[static_cast<std::size_t>(p)];
    const SceneGraph& src = split->subscenes[split->index.at(pair.src_id)];
    const SceneGraph& ref = split->subscenes[split->index.at(pair.ref_id)];
    // Node matches: per anchor object, descriptors once per object, matching per pair.
    StepTimes node;
    std::vector<PointCorrespondence> pooled;
    std::vector<Eigen::Vector3f> src_pts, ref_pts;
    std::vector<std::pair<LocalFeatures, LocalFeatures>> feats;
    node.features = CpuMs([&] {
      for (std::int32_t id : pair.anchor_ids) {
        const SceneObject* a = src.FindObject(id);
        const SceneObject* b = ref.FindObject(id);
        if (a == nullptr || b == nullptr) continue;
        feats.emplace_back(ComputeFpfhFeatures(a->points.xyz, fc), ComputeFpfhFeatures(b->points.xyz, fc));
        src_pts.insert(src_pts.end(), a->points.xyz.begin(), a->points.xyz.end());
        ref_pts.insert(ref_pts.end(), b->points.xyz.begin(), b->points.xyz.end());
        node.keypoints += feats.back().first.size() + feats.back().second.size();
      }
    });
    node.points = src_pts.size() + ref_pts.size();
    node.matching = CpuMs([&] {
      for (const auto& [a, b] : feats) {
        const auto c = MatchFeatures(a, b, mc);
        pooled.insert(pooled.end(), c.begin(), c.end());
      }
    });
    TimeFitAndIcp(pooled, src_pts, ref_pts, node);

    StepTimes full;
    const auto& sc = src.scan_cloud->points.xyz;
    const auto& rc = ref.scan_cloud->points.xyz;
    LocalFeatures fs, fr;
    full.features = CpuMs([&] {
      fs = ComputeFpfhFeatures(sc, fc);
      fr = ComputeFpfhFeatures(rc, fc);
    });
    full.points = sc.size() + rc.size();
    full.keypoints = fs.size() + fr.size();
    std::vector<PointCorrespondence> corr;
    full.matching = CpuMs([&] { corr = MatchFeatures(fs, fr, mc); });
    TimeFitAndIcp(corr, sc, rc, full);
    for (const auto* t : {&node, &full}) {
      StepTimes& acc = t == &node ? sum_node : sum_full;
      acc.features += t->features;
      acc.matching += t->matching;
      acc.fit_own += t->fit_own;
      acc.fit_pcl += t->fit_pcl;
      acc.icp += t->icp;
      std::printf("%3d | %-5s | %6zu %6zu %5zu %.3f | %8.1f %8.1f %8.1f %8.1f %8.1f | %d/%d\n", p + 1,
                  t == &node ? "node" : "full", t->points, t->keypoints, t->correspondences,
                  t->inlier_ratio, t->features, t->matching, t->fit_own, t->fit_pcl, t->icp,
                  t->own_inliers, t->pcl_inliers);
    }
  }
  // Mutual-NN search: brute force (GEMM) vs 33-d kd-tree, on the same pairs' whole clouds and on
  // their anchor objects one by one.
  for (int p = 0; p < n; ++p) {
    const SubscenePair& pair = split->pairs[static_cast<std::size_t>(p)];
    const SceneGraph& src = split->subscenes[split->index.at(pair.src_id)];
    const SceneGraph& ref = split->subscenes[split->index.at(pair.ref_id)];
    FeatureMatchConfig brute;
    brute.search = FeatureSearch::kBruteForce;
    FeatureMatchConfig tree;
    tree.search = FeatureSearch::kKdTree;
    const auto fs = ComputeFpfhFeatures(src.scan_cloud->points.xyz, fc);
    const auto fr = ComputeFpfhFeatures(ref.scan_cloud->points.xyz, fc);
    const double full_brute = CpuMs([&] { MatchFeatures(fs, fr, brute); });
    const double full_tree = CpuMs([&] { MatchFeatures(fs, fr, tree); });
    double obj_brute = 0;
    double obj_tree = 0;
    for (std::int32_t id : pair.anchor_ids) {
      const SceneObject* a = src.FindObject(id);
      const SceneObject* b = ref.FindObject(id);
      if (a == nullptr || b == nullptr) continue;
      const auto oa = ComputeFpfhFeatures(a->points.xyz, fc);
      const auto ob = ComputeFpfhFeatures(b->points.xyz, fc);
      obj_brute += CpuMs([&] { MatchFeatures(oa, ob, brute); });
      obj_tree += CpuMs([&] { MatchFeatures(oa, ob, tree); });
    }
    std::printf("search, pair %d: whole clouds %zu x %zu brute %.1f ms kd-tree %.1f ms | anchor objects brute %.1f ms kd-tree %.1f ms\n",
                p + 1, fs.size(), fr.size(), full_brute, full_tree, obj_brute, obj_tree);
  }
  // Points per label and thickness, over every sub-scene of the split.
  struct LabelStats {
    std::size_t points = 0;
    std::vector<float> thickness;
  };
  std::map<std::string, LabelStats> labels;
  std::size_t all_points = 0;
  std::size_t planar_points = 0;
  const RegistrationConfig rc;
  for (const SceneGraph& g : split->subscenes) {
    for (const SceneObject& o : g.objects) {
      LabelStats& l = labels[o.label];
      l.points += o.points.size();
      l.thickness.push_back(ObjectThickness(o));
      all_points += o.points.size();
      if (IsPlanarObject(o, rc.planar_object_thickness)) planar_points += o.points.size();
    }
  }
  std::vector<std::pair<std::size_t, std::string>> by_points;
  for (const auto& [label, l] : labels) by_points.emplace_back(l.points, label);
  std::sort(by_points.rbegin(), by_points.rend());
  std::printf("object points in planar objects (thickness < %.3f m): %.1f %% of %zu, %zu sub-scenes\n",
              rc.planar_object_thickness, 100.0 * static_cast<double>(planar_points) / static_cast<double>(all_points),
              all_points, split->subscenes.size());
  for (std::size_t i = 0; i < std::min<std::size_t>(12, by_points.size()); ++i) {
    LabelStats& l = labels[by_points[i].second];
    std::sort(l.thickness.begin(), l.thickness.end());
    std::printf("  %-12s %5.1f %% of points, %4zu objects, thickness median %.3f m (min %.3f, max %.3f)\n",
                by_points[i].second.c_str(), 100.0 * static_cast<double>(l.points) / static_cast<double>(all_points),
                l.thickness.size(), l.thickness[l.thickness.size() / 2], l.thickness.front(), l.thickness.back());
  }
  for (const auto* t : {&sum_node, &sum_full}) {
    std::printf("mean %-5s: features %.1f  matching %.1f  fit own %.1f  fit pcl %.1f  icp %.1f ms\n",
                t == &sum_node ? "node" : "full", t->features / n, t->matching / n, t->fit_own / n,
                t->fit_pcl / n, t->icp / n);
  }
  return 0;
}

}  // namespace
}  // namespace sgalign

int main(int argc, char** argv) {
  std::string mode;
  std::string dataset;
  int n = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--ransac" || a == "--threads") mode = a;
    else if (a == "--dataset" && i + 1 < argc) {
      mode = a;
      dataset = argv[++i];
    } else if ((a == "--trials" || a == "--repeats" || a == "--pairs") && i + 1 < argc) n = std::stoi(argv[++i]);
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (mode == "--ransac") return sgalign::RansacMain(n > 0 ? n : 20);
  if (mode == "--threads") return sgalign::ThreadsMain(n > 0 ? n : 5);
  if (mode == "--dataset") return sgalign::DatasetMain(dataset, n > 0 ? n : 5);
  std::fprintf(stderr, "usage: geometry_steps_bench --ransac [--trials N] | --threads [--repeats R] | --dataset DIR [--pairs N]\n");
  return 2;
}
