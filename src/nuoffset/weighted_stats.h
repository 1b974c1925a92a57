/// @file weighted_stats.h
/// @brief Area-weighted statistics of sampled values (offsets, deviations).
#pragma once

#include <cstddef>

namespace nuoffset {

/// Count, weight, weighted mean and RMS, extremes and largest magnitude of values added with
/// weights (e.g. the areas, in squared world units, the samples stand for). Values keep their
/// unit; non-finite values are skipped. Call finish() before reading mean and rms.
struct WeightedStats {
  size_t count = 0;
  double area = 0;  ///< sum of the weights
  double mean = 0, rms = 0, maxAbs = 0, min = 0, max = 0;

  void add(double value, double weight);
  /// Add another set's samples (before finish() on either).
  void merge(const WeightedStats& other);
  /// Compute mean and rms (0 when no weight was added).
  void finish();

 private:
  double sum_ = 0, sum2_ = 0;
};

}  // namespace nuoffset
