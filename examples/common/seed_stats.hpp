#pragma once
// Statistics over the seeds of a study: the mean and the sample standard deviation (0 for one
// seed), and their "mean ± std" text.

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace nasrl_examples {

inline double mean_of(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return values.empty() ? NAN : sum / static_cast<double>(values.size());
}

inline double std_of(const std::vector<double>& values) {
  if (values.size() < 2) return 0.0;
  const double mean = mean_of(values);
  double squares = 0;
  for (double v : values) squares += (v - mean) * (v - mean);
  return std::sqrt(squares / static_cast<double>(values.size() - 1));
}

inline std::string mean_std(const std::vector<double>& values, int precision) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f ± %.*f", precision, mean_of(values), precision,
                std_of(values));
  return text;
}

}  // namespace nasrl_examples
