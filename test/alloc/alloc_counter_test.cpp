// The counter itself must see allocations, or a zero from it proves nothing.
#include "alloc_counter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cstdlib>
#include <memory>
#include <vector>

namespace softwalk::test {
namespace {

// The compiler may remove an allocation whose result is unused: publish it.
void* volatile g_sink = nullptr;

TEST(AllocCounter, SeesOperatorNewAndMalloc) {
  CountAllocations scope;
  auto p = std::make_unique<int>(3);
  g_sink = p.get();
  std::vector<double> v(100);
  g_sink = v.data();
  void* raw = std::malloc(64);
  g_sink = raw;
  std::free(raw);
  EXPECT_GE(scope.count(), 3u);
}

TEST(AllocCounter, SeesEigenDynamicResize) {
  CountAllocations scope;
  Eigen::VectorXd x(1000);
  x.setOnes();
  EXPECT_GE(scope.count(), 1u);
}

}  // namespace
}  // namespace softwalk::test
