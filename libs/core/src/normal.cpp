#include "civnav/core/normal.h"

#include <cmath>

namespace civnav::core {

namespace {
constexpr double kR = 3.442619855899;          // start of the tail
constexpr double kV = 9.91256303526217e-3;     // area of each layer
constexpr double kScale = 4503599627370496.0;  // 2^52
double Uniform(std::mt19937_64& e) {           // (0, 1)
  return (static_cast<double>(e() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}
}  // namespace

ZigguratNormal::ZigguratNormal() {
  // Marsaglia and Tsang (2000), "The ziggurat method for generating random variables", table
  // set-up of their RNOR, with 2^52 in place of 2^31.
  double dn = kR, tn = dn;
  const double q = kV / std::exp(-0.5 * dn * dn);
  k_[0] = static_cast<uint64_t>((dn / q) * kScale);
  k_[1] = 0;
  w_[0] = q / kScale;
  w_[127] = dn / kScale;
  f_[0] = 1.0;
  f_[127] = std::exp(-0.5 * dn * dn);
  for (int i = 126; i >= 1; --i) {
    dn = std::sqrt(-2.0 * std::log(kV / dn + std::exp(-0.5 * dn * dn)));
    k_[i + 1] = static_cast<uint64_t>((dn / tn) * kScale);
    tn = dn;
    f_[i] = std::exp(-0.5 * dn * dn);
    w_[i] = dn / kScale;
  }
}

const ZigguratNormal& ZigguratNormal::Get() {
  static const ZigguratNormal tables;
  return tables;
}

double ZigguratNormal::Slow(std::mt19937_64& engine, int64_t h, unsigned layer) const {
  for (;;) {
    const double x = static_cast<double>(h) * w_[layer];
    if (layer == 0) {  // the tail beyond kR (Marsaglia 1964)
      double tx, ty;
      do {
        tx = -std::log(Uniform(engine)) / kR;
        ty = -std::log(Uniform(engine));
      } while (ty + ty < tx * tx);
      return h > 0 ? kR + tx : -kR - tx;
    }
    if (f_[layer] + Uniform(engine) * (f_[layer - 1] - f_[layer]) < std::exp(-0.5 * x * x)) {
      return x;
    }
    const uint64_t u = engine();
    layer = static_cast<unsigned>(u & 127u);
    h = static_cast<int64_t>(u) >> 11;
    if (static_cast<uint64_t>(h < 0 ? -h : h) < k_[layer])
      return static_cast<double>(h) * w_[layer];
  }
}

}  // namespace civnav::core
