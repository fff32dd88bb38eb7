// LiDAR ray casting against a 2.5D world: a height field (ground, curbs, stairs, voids) plus
// vertical primitives (yawed boxes, vertical cylinders). Used by the synthetic world (cad-sim).
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

namespace cad {

// Ground heights on a regular grid; cell (ix, iy) covers [x0 + ix*res, x0 + (ix+1)*res) etc.
// A NaN surface marks a void cell (water, a pool, a cliff): no return from it; a ray that
// descends below the cell's void_floor there is absorbed (water surface), -inf means bottomless.
// Outside the grid there is no ground.
struct HeightFieldSpec {
  double x0, y0, resolution;
  int nx, ny;
};

class HeightField {
 public:
  // surface and void_floor hold ny * nx values, row-major (iy * nx + ix).
  HeightField(const HeightFieldSpec& spec, std::vector<float> surface_heights, std::vector<float> void_floors,
              int block_cells = 16);

  const HeightFieldSpec& spec() const { return spec_; }
  float surface(int ix, int iy) const { return surface_[static_cast<std::size_t>(iy) * spec_.nx + ix]; }
  float void_floor(int ix, int iy) const { return void_floor_[static_cast<std::size_t>(iy) * spec_.nx + ix]; }
  // Highest surface or void floor in block (bx, by); -inf when the block has nothing to hit.
  float block_max(int bx, int by) const { return block_max_[static_cast<std::size_t>(by) * blocks_x_ + bx]; }
  int block_cells() const { return block_cells_; }
  int blocks_x() const { return blocks_x_; }
  int blocks_y() const { return blocks_y_; }

 private:
  HeightFieldSpec spec_;
  std::vector<float> surface_, void_floor_, block_max_;
  int block_cells_, blocks_x_, blocks_y_;
};

// A box with vertical sides, yawed about z: centre (cx, cy), half extents (hx, hy) along its own
// axes, heights [z0, z1].
struct Box {
  double cx, cy, yaw, hx, hy, z0, z1;
  std::uint32_t object_id;
};

// A vertical cylinder: axis (cx, cy), radius, heights [z0, z1].
struct Cylinder {
  double cx, cy, radius, z0, z1;
  std::uint32_t object_id;
};

enum class HitKind : std::uint8_t { kNone = 0, kGround = 1, kObject = 2, kAbsorbed = 3 };

struct Hit {
  double range = std::numeric_limits<double>::infinity();  // along the unit direction
  double cos_incidence = 0.0;                              // |cos| between ray and surface normal
  std::uint32_t object_id = 0;                             // 0 for the ground
  HitKind kind = HitKind::kNone;
};

struct Ray {
  double ox, oy, oz, dx, dy, dz;  // direction of unit length
};

// Nearest hit within max_range for each ray (kNone: nothing within range). Throws
// std::invalid_argument on non-finite input.
std::vector<Hit> cast_rays(const HeightField& ground, const std::vector<Box>& boxes,
                           const std::vector<Cylinder>& cylinders, const std::vector<Ray>& rays, double max_range);

}  // namespace cad
