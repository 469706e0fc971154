#include "core/rng.h"

#include <cmath>

#include "core/errors.h"

namespace trnsim {
namespace {
uint64_t SplitMix64(uint64_t* x) {
  uint64_t z = (*x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
}  // namespace

uint64_t Fnv1a64(std::string_view text) {
  uint64_t h = 0xCBF29CE484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001B3ULL;
  }
  return h;
}

Rng::Rng(uint64_t key) {
  uint64_t x = key;
  for (auto& word : s_) word = SplitMix64(&x);
}

uint64_t Rng::NextU64() {
  const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = Rotl(s_[3], 45);
  return result;
}

double Rng::Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

uint64_t Rng::UniformIndex(uint64_t n) {
  TRNSIM_DEMAND(n > 0);
  __uint128_t m = static_cast<__uint128_t>(NextU64()) * n;
  uint64_t low = static_cast<uint64_t>(m);
  if (low < n) {
    const uint64_t threshold = (0 - n) % n;
    while (low < threshold) {
      m = static_cast<__uint128_t>(NextU64()) * n;
      low = static_cast<uint64_t>(m);
    }
  }
  return static_cast<uint64_t>(m >> 64);
}

double Rng::Normal() {
  while (true) {
    const double u = 2.0 * Uniform() - 1.0;
    const double v = 2.0 * Uniform() - 1.0;
    const double s = u * u + v * v;
    if (s > 0.0 && s < 1.0) return u * std::sqrt(-2.0 * std::log(s) / s);
  }
}

int64_t Rng::Poisson(double mean) {
  TRNSIM_DEMAND(mean >= 0.0 && std::isfinite(mean));
  if (mean == 0.0) return 0;
  if (mean > 1000.0) {
    const double x = std::floor(mean + std::sqrt(mean) * Normal() + 0.5);
    return x < 0.0 ? 0 : static_cast<int64_t>(x);
  }
  // Inversion by sequential search, in chunks to avoid underflow of exp(-mean).
  int64_t k = 0;
  double remaining = mean;
  while (true) {
    const double step = remaining > 500.0 ? 500.0 : remaining;
    remaining -= step;
    double p = std::exp(-step);
    double cdf = p;
    const double u = Uniform();
    int64_t j = 0;
    while (u > cdf && j < 100000) {
      ++j;
      p *= step / static_cast<double>(j);
      cdf += p;
    }
    k += j;
    if (remaining <= 0.0) return k;
  }
}

Rng RngStreams::Stream(std::string_view name) const {
  uint64_t x = seed_;
  uint64_t key = SplitMix64(&x);
  x = key ^ (run_index_ * 0xD1B54A32D192ED03ULL);
  key = SplitMix64(&x);
  x = key ^ Fnv1a64(name);
  key = SplitMix64(&x);
  return Rng(key);
}

}  // namespace trnsim
