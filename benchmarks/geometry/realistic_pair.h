// The 3RScan-sized synthetic pair the geometry benchmarks share: an 8 m x 5 m room with 30 pieces
// of furniture at 200 points per square metre, cut into two overlapping sub-scenes of about 25k
// points and 26 objects each (benchmark.md: 21k-27k points, 23-35 objects per sub-scene), each
// moved by a random yaw and translation. `resampled`: the reference comes from the same room
// sampled anew, so the two sub-scenes share no point (two scans of one place); otherwise they
// share the points of their overlap, as sub-scenes cut from one 3RScan mesh do.
#pragma once

#include <cstdint>
#include <ctime>

#include "tests/support/synthetic_scenes.h"

namespace sgalign {

inline SyntheticPair RealisticPair(std::uint64_t seed, bool resampled = false) {
  SyntheticRoomConfig rc;
  rc.width = 8.F;
  rc.depth = 5.F;
  rc.furniture = 30;
  rc.density = 200.F;
  rc.seed = seed;
  const SceneGraph room = MakeSyntheticRoom(rc);
  SyntheticPairConfig pc;
  pc.seed = seed * 31 + 7;
  if (!resampled) return MakeSyntheticPair(room, rc.width, pc);
  rc.sampling_seed = seed * 977 + 3;
  return MakeSyntheticPair(room, MakeSyntheticRoom(rc), rc.width, pc);
}

// CPU time of the whole process (all threads), milliseconds: less sensitive than wall time to
// other processes sharing the machine's cores.
inline double ProcessCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) / 1e6;
}

}  // namespace sgalign
