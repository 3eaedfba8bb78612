// Accuracy and time of the node-match-based registration over voxel size, normal radius and FPFH
// radius, on the realistic pairs with shared points (sub-scenes of one scan) and resampled (two
// scans of one room: no shared point). docs/geometry.md explains the defaults with these figures.
//
// Usage: geometry_parameter_sweep [--pairs N]
#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "benchmarks/geometry/realistic_pair.h"
#include "sgalign/geometry/metrics/registration_metrics.h"
#include "sgalign/geometry/registration.h"

namespace sgalign {
namespace {

struct Case {
  SceneGraph source, reference;
  std::vector<ObjectMatch> matches;
  Eigen::Matrix4f gt;
  std::vector<Eigen::Vector3f> overlap;
};

int Main(int pairs) {
  std::vector<Case> rooms;
  std::vector<Case> resampled;
  for (int p = 0; p < pairs; ++p) {
    const SyntheticPair a = RealisticPair(static_cast<std::uint64_t>(p + 1));
    rooms.push_back({a.source, a.reference, a.anchors, a.gt, a.overlap_source_points});
    const SyntheticPair b = RealisticPair(static_cast<std::uint64_t>(p + 1), /*resampled=*/true);
    resampled.push_back({b.source, b.reference, b.anchors, b.gt, b.overlap_source_points});
  }
  std::printf("voxel  normal_r  fpfh_r | shared points: RR  mean_RRE  mean_RTEcm  cpu_ms | resampled: RR  mean_RRE  mean_RTEcm  cpu_ms\n");
  for (float voxel : {0.025F, 0.03F, 0.05F}) {
    for (float nr : {0.10F, 0.12F, 0.15F}) {
      for (float fr : {0.20F, 0.25F, 0.30F}) {
        if (fr <= nr) continue;
        RegistrationConfig cfg;
        cfg.features.voxel_size = voxel;
        cfg.features.normal_radius = nr;
        cfg.features.feature_radius = fr;
        const auto eval = [&](const std::vector<Case>& cases, double* cpu) {
          int ok = 0;
          double rre = 0, rte = 0;
          for (const auto& c : cases) {
            const double t0 = ProcessCpuMs();
            const auto r = RegisterFromObjectMatches(c.source, c.reference, c.matches, cfg);
            if (cpu) *cpu += ProcessCpuMs() - t0;
            if (!r.ok() || !r->success) continue;
            if (GroundTruthRmse(c.overlap, r->transform, c.gt) < kRegistrationRecallRmse) {
              ++ok;
              rre += RelativeRotationErrorDeg(r->transform, c.gt);
              rte += RelativeTranslationErrorCm(r->transform, c.gt);
            }
          }
          return std::array<double, 3>{static_cast<double>(ok), ok ? rre / ok : -1, ok ? rte / ok : -1};
        };
        double cpu = 0;
        double cpu_resampled = 0;
        const auto room = eval(rooms, &cpu);
        const auto res = eval(resampled, &cpu_resampled);
        std::printf("%5.3f  %8.2f  %6.2f | %14.0f/%d  %8.3f  %10.2f  %6.0f | %10.0f/%d  %8.3f  %10.2f  %6.0f\n", voxel, nr, fr,
                    room[0], pairs, room[1], room[2], cpu / pairs, res[0], pairs, res[1], res[2],
                    cpu_resampled / pairs);
        std::fflush(stdout);
      }
    }
  }
  return 0;
}

}  // namespace
}  // namespace sgalign

int main(int argc, char** argv) {
  int pairs = 5;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--pairs") pairs = std::stoi(argv[i + 1]);
  return sgalign::Main(pairs);
}
