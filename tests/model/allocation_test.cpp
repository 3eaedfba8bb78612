// Steady-state Embed() calls do no heap allocation (style.md: "inference buffers are sized once
// per model; no allocation per layer call in the hot loop"). This executable replaces malloc
// and friends with counting versions that forward to glibc's implementation, so it runs alone.
#include <atomic>
#include <cstddef>
#include <cstdlib>

#include <gtest/gtest.h>

#include "sgalign/model/random_init.h"
#include "sgalign/model/sgaligner_model.h"
#include "tests/model/model_test_util.h"

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);
}

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(alignment, size);
  return *out == nullptr ? 12 /* ENOMEM */ : 0;
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
void free(void* p) { __libc_free(p); }
}

namespace sgalign::model {
namespace {

TEST(CountingAllocatorTest, SeesAllocations) {
  const long before = g_allocations.load();
  void* volatile p = std::malloc(64);
  std::free(p);
  EXPECT_EQ(g_allocations.load() - before, 1);
}

class AllocationTest : public ::testing::TestWithParam<const char*> {};

TEST_P(AllocationTest, RepeatedEmbedWithAWorkspaceDoesNotAllocate) {
  const Modalities enabled = Modalities::Parse(GetParam()).value();
  RandomInitOptions options;
  options.vocab_size = 164;
  const auto model = SgalignerModel::FromWeights(RandomInitWeights(options)).value();
  const SceneFeatures scene = testing::RandomScene(1, 30, 512, 164);
  EmbeddingWorkspace workspace;
  SceneEmbeddings out;
  ASSERT_TRUE(model->Embed(scene, scene.centre, enabled, &workspace, &out).ok());
  const long before = g_allocations.load();
  const Status s = model->Embed(scene, scene.centre, enabled, &workspace, &out);
  const long allocations = g_allocations.load() - before;
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(allocations, 0);
}

INSTANTIATE_TEST_SUITE_P(Modalities, AllocationTest,
                         ::testing::Values("P,S,R,A", "P", "S", "R", "A"));

}  // namespace
}  // namespace sgalign::model
