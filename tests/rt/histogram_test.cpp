#include "rt/histogram.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rt/alloc_guard.h"

namespace incline::rt {
namespace {

using H = LatencyHistogram;

TEST(LatencyHistogram, BucketsCoverEveryValueWithBoundedWidth) {
  std::vector<std::int64_t> values;
  for (std::int64_t v = 0; v < 5000; ++v) values.push_back(v);
  for (int e = 7; e <= H::kMaxExponent; ++e) {
    const std::int64_t p = std::int64_t{1} << e;
    for (std::int64_t d : {-1, 0, 1, 2}) values.push_back(p + d);
    values.push_back(p + p / 3);
  }
  values.push_back(H::kMaxResolvedNs);
  std::size_t prev_bucket = 0;
  std::int64_t prev_value = -1;
  for (const auto v : values) {
    const auto b = H::bucket_of(v);
    ASSERT_LT(b, H::kBucketCount);
    const auto lo = H::bucket_lower_ns(b);
    const auto w = H::bucket_width_ns(b);
    ASSERT_LE(lo, v) << v;
    ASSERT_LT(v, lo + w) << v;
    if (v >= H::kSubBuckets) {
      ASSERT_LE(w * H::kSubBuckets, lo) << "bucket wider than 1/64 of its lower bound at " << v;
    } else {
      ASSERT_EQ(w, 1);
    }
    if (v > prev_value) {
      ASSERT_GE(b, prev_bucket) << "bucket index not monotonic at " << v;
    }
    prev_bucket = b;
    prev_value = v;
  }
  EXPECT_EQ(H::bucket_of(H::kMaxResolvedNs), H::kBucketCount - 1);
}

TEST(LatencyHistogram, EmptyReportsZeros) {
  H h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.percentile(0.5), 0);
  EXPECT_EQ(h.max(), 0);
  EXPECT_EQ(h.min(), 0);
  const auto s = h.summary();
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.p99_ns, 0);
}

TEST(LatencyHistogram, SmallValuesAreExact) {
  H h;
  for (int v = 1; v <= 100; ++v) h.record(v);
  EXPECT_EQ(h.count(), 100u);
  EXPECT_EQ(h.min(), 1);
  EXPECT_EQ(h.max(), 100);
  EXPECT_EQ(h.percentile(0.5), 50);
  EXPECT_EQ(h.percentile(0.99), 99);
  EXPECT_EQ(h.percentile(0.999), 100);
  EXPECT_EQ(h.percentile(1.0), 100);
  EXPECT_EQ(h.percentile(0.0), 1);
  EXPECT_DOUBLE_EQ(h.mean(), 50.5);
}

TEST(LatencyHistogram, SingleLargeValueIsReportedExactlyThroughClamping) {
  H h;
  h.record(123'456'789);
  EXPECT_EQ(h.percentile(0.5), 123'456'789);
  EXPECT_EQ(h.summary().p999_ns, 123'456'789);
}

TEST(LatencyHistogram, NegativeValuesCountAsZeroAndHugeOnesSaturate) {
  H h;
  h.record(-5);
  EXPECT_EQ(h.min(), 0);
  EXPECT_EQ(h.bucket_count(0), 1u);
  h.record(H::kMaxResolvedNs);
  EXPECT_EQ(h.saturated(), 0u);  // the last resolved value is not saturated
  h.record(H::kMaxResolvedNs + 1);
  EXPECT_EQ(h.saturated(), 1u);
  h.record(std::int64_t{1} << 50);
  EXPECT_EQ(h.saturated(), 2u);
  EXPECT_EQ(h.max(), std::int64_t{1} << 50);  // max stays exact
  EXPECT_EQ(h.count(), 4u);
}

std::int64_t exact_percentile(std::vector<std::int64_t> v, double q) {
  const auto n = v.size();
  auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(n)));
  rank = std::clamp<std::size_t>(rank, 1, n);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(rank - 1), v.end());
  return v[rank - 1];
}

void expect_within_one_percent(const std::vector<std::int64_t>& samples) {
  H h;
  for (const auto s : samples) h.record(s);
  const auto summary = h.summary();
  for (const double q : {0.0001, 0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99, 0.999, 0.9999, 1.0}) {
    const auto exact = exact_percentile(samples, q);
    const auto est = h.percentile(q);
    const double rel = std::fabs(static_cast<double>(est - exact)) / static_cast<double>(exact);
    EXPECT_LE(rel, 0.01) << "q=" << q << " exact=" << exact << " estimate=" << est;
    // The bound the bucket layout guarantees is 1/128.
    EXPECT_LE(rel, 1.0 / 128.0 + 1e-12) << "q=" << q;
  }
  EXPECT_EQ(summary.p50_ns, h.percentile(0.5));
  EXPECT_EQ(summary.p99_ns, h.percentile(0.99));
  EXPECT_EQ(summary.p999_ns, h.percentile(0.999));
  EXPECT_EQ(summary.max_ns, *std::max_element(samples.begin(), samples.end()));
  EXPECT_EQ(summary.min_ns, *std::min_element(samples.begin(), samples.end()));
}

TEST(LatencyHistogram, PercentilesWithinOnePercentOnLogNormalLatencies) {
  std::mt19937_64 rng(20240601);
  std::lognormal_distribution<double> dist(std::log(20'000.0), 1.5);  // ~20 us median, heavy tail
  std::vector<std::int64_t> samples(200'000);
  for (auto& s : samples) s = std::max<std::int64_t>(1, static_cast<std::int64_t>(dist(rng)));
  expect_within_one_percent(samples);
}

TEST(LatencyHistogram, PercentilesWithinOnePercentAcrossNanosecondsToSeconds) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(0.0, 10.0);  // 1 ns .. 10 s, log-uniform
  std::vector<std::int64_t> samples(100'000);
  for (auto& s : samples) {
    s = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::pow(10.0, exponent(rng))));
  }
  expect_within_one_percent(samples);
}

TEST(LatencyHistogram, MergeEqualsRecordingEverythingInOne) {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<std::int64_t> dist(1, 50'000'000);
  H a, b, all;
  for (int i = 0; i < 10'000; ++i) {
    const auto v = dist(rng);
    (i % 3 == 0 ? a : b).record(v);
    all.record(v);
  }
  H merged = a;
  merged.merge(b);
  EXPECT_EQ(merged.count(), all.count());
  EXPECT_EQ(merged.min(), all.min());
  EXPECT_EQ(merged.max(), all.max());
  for (std::size_t i = 0; i < H::kBucketCount; ++i) {
    ASSERT_EQ(merged.bucket_count(i), all.bucket_count(i)) << i;
  }
  EXPECT_EQ(merged.percentile(0.99), all.percentile(0.99));
  EXPECT_NEAR(merged.mean(), all.mean(), 1e-6 * all.mean());

  H empty;
  merged.merge(empty);
  EXPECT_EQ(merged.count(), all.count());
  empty.merge(a);
  EXPECT_EQ(empty.min(), a.min());
  EXPECT_EQ(empty.count(), a.count());
}

TEST(LatencyHistogram, ResetForgetsEverything) {
  H h;
  h.record(1000);
  h.record(H::kMaxResolvedNs + 10);
  h.reset();
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.saturated(), 0u);
  EXPECT_EQ(h.max(), 0);
  EXPECT_EQ(h.percentile(1.0), 0);
}

TEST(LatencyHistogram, RecordMergeAndSummaryDoNotAllocate) {
  ASSERT_TRUE(AllocCounter::hook_installed());
  H h, other;
  other.record(5);
  AllocCounter allocs;
  LatencySummary s;
  {
    AllocScope scope(allocs);
    for (std::int64_t i = 0; i < 100'000; ++i) h.record(i * 977);
    h.merge(other);
    s = h.summary();
  }
  EXPECT_GT(s.p99_ns, 0);
  EXPECT_EQ(allocs.allocations(), 0u);
}

}  // namespace
}  // namespace incline::rt
