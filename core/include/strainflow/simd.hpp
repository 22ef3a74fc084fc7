// SPDX-License-Identifier: Apache-2.0
// Block kernels compiled three times: for the x86-64 baseline every build
// targets (SSE2), for AVX2, which nearly every lab PC since 2013 has, and
// for AVX-512F (Intel since Skylake-SP, AMD since Zen 4). The same source,
// the same operations in the same order, only wider registers: nothing is
// contracted into FMA (AVX-512F has FMA, so every target builds with
// -ffp-contract=off; AVX2 does not imply FMA) and nothing is reassociated
// (no -ffast-math), so every copy gives the same bits (tests/integration
// checks a whole graph's CSV bytes under each).
//
// A plugin asks once, when it is made, which one this CPU runs, and runs
// the body of its process() through it:
//
//   Condition(...) : simd_(sf::simd::detect()) {}
//   int process(sf_block& b) override {
//     return sf::simd::run(simd_, [&]() SF_KERNEL { ... loops ... return SF_OK; });
//   }
//
// SF_KERNEL (always_inline) puts the lambda's body, and the inline helpers
// it calls, into each target's copy. STRAINFLOW_SIMD in the environment
// caps the choice on any CPU: "baseline" or "avx2" (the benchmarks'
// comparisons, and a check when a result is in doubt); "native" or unset:
// the CPU's best.
#pragma once

#include <cstdlib>
#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__)
#define SF_SIMD_X86 1
#define SF_KERNEL __attribute__((always_inline))
#else
#define SF_KERNEL
#endif

namespace sf::simd {

enum class Level { kBaseline, kAvx2, kAvx512 };

inline const char* name(Level l) { return l == Level::kAvx512 ? "avx512" : l == Level::kAvx2 ? "avx2" : "baseline"; }

// STRAINFLOW_SIMD's values: "baseline", "avx2", or "native" (the same as
// unset). The graph loader refuses any other before a node is made.
inline bool known_setting(const char* v) {
  return std::strcmp(v, "baseline") == 0 || std::strcmp(v, "avx2") == 0 || std::strcmp(v, "native") == 0;
}

// What this CPU runs, at most what STRAINFLOW_SIMD allows.
inline Level detect() {
  const char* e = std::getenv("STRAINFLOW_SIMD");
  if (e && std::strcmp(e, "baseline") == 0) return Level::kBaseline;
#ifdef SF_SIMD_X86
  const bool cap_avx2 = e && std::strcmp(e, "avx2") == 0;
  if (!cap_avx2 && __builtin_cpu_supports("avx512f")) return Level::kAvx512;
  if (__builtin_cpu_supports("avx2")) return Level::kAvx2;
#endif
  return Level::kBaseline;
}

#ifdef SF_SIMD_X86
template <class F>
__attribute__((target("avx2"))) auto run_avx2(F& f) {
  return f();
}
template <class F>
__attribute__((target("avx512f"))) auto run_avx512(F& f) {
  return f();
}
#endif

template <class F>
auto run_baseline(F& f) {
  return f();
}

template <class F>
auto run(Level l, F&& f) {
#ifdef SF_SIMD_X86
  if (l == Level::kAvx512) return run_avx512(f);
  if (l == Level::kAvx2) return run_avx2(f);
#else
  (void)l;
#endif
  return run_baseline(f);
}

}  // namespace sf::simd
