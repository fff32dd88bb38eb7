// Geometry of the polar grid shared by the pillarizer, the labels and the decoder.
#pragma once

#include <numbers>

namespace cad {

// A cylinder of radius `radius` around the sensor axis, cut into num_radial x num_directions
// sector pillars. Direction j is centred at -pi + (j + 0.5) * 2pi / num_directions (design.md);
// radial bin i covers [i * dr, (i + 1) * dr). Heights are in the current sensor frame.
struct GridSpec {
  double radius;
  int num_radial;
  int num_directions;
  double z_min;
  double z_max;
  double min_radius;

  // Throws std::invalid_argument naming the offending field.
  void validate() const;

  double radial_step() const { return radius / num_radial; }
  double direction_step() const { return 2.0 * std::numbers::pi / num_directions; }
  // Direction bins are found with an approximate atan2 corrected against the exact bin
  // boundaries; this bound keeps the correction to a single step.
  static constexpr int kMaxDirections = 16384;
};

}  // namespace cad
