// Standard normal variates by the ziggurat method (Marsaglia and Tsang 2000, 128 layers), from
// 64-bit draws of std::mt19937_64. About one engine draw and no logarithm per variate in 98.8%
// of the cases, against two draws, a logarithm and a square root per pair for the polar method;
// and the same numbers with every standard library, whose std::normal_distribution algorithm is
// left open by the standard. The particle filters draw their motion and calibration noise here.
#pragma once

#include <cstdint>
#include <random>

namespace civnav::core {

class ZigguratNormal {
 public:
  /// N(0, 1).
  double operator()(std::mt19937_64& engine) const {
    const uint64_t u = engine();
    const auto layer = static_cast<unsigned>(u & 127u);
    // The top 53 bits as a signed integer in [-2^52, 2^52).
    const int64_t h = static_cast<int64_t>(u) >> 11;
    if (static_cast<uint64_t>(h < 0 ? -h : h) < k_[layer])
      return static_cast<double>(h) * w_[layer];
    return Slow(engine, h, layer);
  }
  /// N(0, sigma^2); 0 without a draw when sigma <= 0.
  double operator()(std::mt19937_64& engine, double sigma) const {
    return sigma > 0.0 ? sigma * (*this)(engine) : 0.0;
  }
  /// The shared tables (built once).
  static const ZigguratNormal& Get();

 private:
  ZigguratNormal();
  double Slow(std::mt19937_64& engine, int64_t h, unsigned layer) const;
  uint64_t k_[128];
  double w_[128], f_[128];
};

}  // namespace civnav::core
