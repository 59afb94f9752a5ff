#pragma once
// Shared helpers for the test suite: seeds, case counts, and the seed in failure messages.
//
// * CEDAR_TEST_SEED=<n>  reruns every randomised test with another seed (default: fixed).
// * CEDAR_TEST_FULL=1    runs the full case counts of the issues (ctest -L long sets it);
//                        without it CI runs the reduced, still seeded, counts.

#include <cstdint>
#include <cstdlib>
#include <random>
#include <string>

namespace cedar::test {

/// The seed of this run: CEDAR_TEST_SEED if set, else the fixed default.
inline std::uint64_t base_seed() {
  if (const char* s = std::getenv("CEDAR_TEST_SEED")) return std::strtoull(s, nullptr, 0);
  return 20261214u;
}

/// A generator for one test, seeded from the run's seed and the test's own salt so that tests
/// do not share streams.
inline std::mt19937_64 rng_for(std::uint64_t salt) {
  std::seed_seq seq{base_seed(), salt, salt >> 32};
  return std::mt19937_64(seq);
}

/// True when the full (long) case counts were asked for.
inline bool full_run() {
  const char* s = std::getenv("CEDAR_TEST_FULL");
  return s != nullptr && std::string(s) == "1";
}

/// The case count: `full` under CEDAR_TEST_FULL=1, else `reduced`.
inline std::size_t cases(std::size_t reduced, std::size_t full) {
  return full_run() ? full : reduced;
}

/// A message naming the seed, for SCOPED_TRACE / failure output, e.g.
/// "seed 20261214 (rerun with CEDAR_TEST_SEED=20261214)".
inline std::string seed_note() {
  const auto s = std::to_string(base_seed());
  return "seed " + s + " (rerun with CEDAR_TEST_SEED=" + s + ")";
}

}  // namespace cedar::test
