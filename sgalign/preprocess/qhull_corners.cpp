#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "sgalign/preprocess/hull_corners.h"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace sgalign::detail {
namespace {

// Qhull's error and warning text goes to this sink, not to the service's stderr.
class NullStream {
 public:
  NullStream() : file_(std::fopen("/dev/null", "w")) {}
  ~NullStream() {
    if (file_ != nullptr) std::fclose(file_);
  }
  NullStream(const NullStream&) = delete;
  NullStream& operator=(const NullStream&) = delete;
  FILE* get() const { return file_ != nullptr ? file_ : stderr; }

 private:
  FILE* file_;
};

}  // namespace

std::optional<std::vector<std::int32_t>> QhullCorners(std::span<const Eigen::Vector3d> points,
                                                      double tolerance) {
  if (points.size() < 4 ||
      points.size() > static_cast<std::size_t>(std::numeric_limits<int>::max() / 3)) {
    return std::nullopt;
  }
  std::vector<coordT> coords(3 * points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    coords[3 * i] = points[i].x();
    coords[3 * i + 1] = points[i].y();
    coords[3 * i + 2] = points[i].z();
  }
  NullStream sink;
  auto qh_state = std::make_unique<qhT>();
  qhT* qh = qh_state.get();
  qh_zero(qh, sink.get());
  // "Pp": no precision warnings; "C-t": pre-merge facets whose centrums are within t.
  std::string command = fmt::format("qhull Pp C-{:.6g}", tolerance);
  const int exit_code = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(),
                                     False, command.data(), nullptr, sink.get());
  std::optional<std::vector<std::int32_t>> out;
  if (exit_code == 0) {
    std::vector<std::int32_t> corners;
    vertexT* vertex = nullptr;
    FORALLvertices {
      corners.push_back(static_cast<std::int32_t>((vertex->point - coords.data()) / 3));
    }
    std::sort(corners.begin(), corners.end());
    out = std::move(corners);
  }
  qh_freeqhull(qh, !qh_ALL);
  int still_long = 0;
  int total_long = 0;
  qh_memfreeshort(qh, &still_long, &total_long);
  return out;
}

}  // namespace sgalign::detail
