#include "cad/grid_spec.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cad {

namespace {
void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument("GridSpec: " + message);
}
}  // namespace

void GridSpec::validate() const {
  require(std::isfinite(radius) && radius > 0.0, "radius must be a positive finite number of metres");
  require(num_radial >= 1, "num_radial must be at least 1");
  require(num_directions >= 4 && num_directions <= kMaxDirections,
          "num_directions must be in [4, " + std::to_string(kMaxDirections) + "]");
  require(std::isfinite(z_min) && std::isfinite(z_max) && z_min < z_max,
          "z_min and z_max must be finite with z_min < z_max");
  require(static_cast<long long>(num_radial) * num_directions < (1LL << 31),
          "num_radial * num_directions must be below 2^31");
  require(std::isfinite(min_radius) && min_radius >= 0.0 && min_radius < radius,
          "min_radius must be finite, >= 0 and below radius");
}

}  // namespace cad
