#include "cad/raycast.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cad {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

// Primitives listed per height-field block (CSR), so a ray tests only what lies on its way.
struct ObjectGrid {
  std::vector<std::uint32_t> start, items;  // items[start[b] .. start[b + 1]) for block b
};

void footprint_bounds(const Box& b, double& x0, double& y0, double& x1, double& y1) {
  const double ex = std::fabs(std::cos(b.yaw)) * b.hx + std::fabs(std::sin(b.yaw)) * b.hy;
  const double ey = std::fabs(std::sin(b.yaw)) * b.hx + std::fabs(std::cos(b.yaw)) * b.hy;
  x0 = b.cx - ex, x1 = b.cx + ex, y0 = b.cy - ey, y1 = b.cy + ey;
}

void footprint_bounds(const Cylinder& c, double& x0, double& y0, double& x1, double& y1) {
  x0 = c.cx - c.radius, x1 = c.cx + c.radius, y0 = c.cy - c.radius, y1 = c.cy + c.radius;
}

ObjectGrid build_object_grid(const HeightField& ground, const std::vector<Box>& boxes,
                             const std::vector<Cylinder>& cylinders) {
  const HeightFieldSpec& s = ground.spec();
  const double block = s.resolution * ground.block_cells();
  const int bx_n = ground.blocks_x(), by_n = ground.blocks_y();
  std::vector<std::vector<std::uint32_t>> lists(static_cast<std::size_t>(bx_n) * by_n);
  auto insert = [&](std::uint32_t item, double x0, double y0, double x1, double y1) {
    const int bx0 = std::max(0, static_cast<int>(std::floor((x0 - s.x0) / block)));
    const int by0 = std::max(0, static_cast<int>(std::floor((y0 - s.y0) / block)));
    const int bx1 = std::min(bx_n - 1, static_cast<int>(std::floor((x1 - s.x0) / block)));
    const int by1 = std::min(by_n - 1, static_cast<int>(std::floor((y1 - s.y0) / block)));
    for (int by = by0; by <= by1; ++by)
      for (int bx = bx0; bx <= bx1; ++bx) lists[static_cast<std::size_t>(by) * bx_n + bx].push_back(item);
  };
  double x0, y0, x1, y1;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    footprint_bounds(boxes[i], x0, y0, x1, y1);
    insert(static_cast<std::uint32_t>(i), x0, y0, x1, y1);
  }
  for (std::size_t i = 0; i < cylinders.size(); ++i) {
    footprint_bounds(cylinders[i], x0, y0, x1, y1);
    insert(static_cast<std::uint32_t>(boxes.size() + i), x0, y0, x1, y1);
  }
  ObjectGrid grid;
  grid.start.push_back(0);
  for (const auto& list : lists) {
    grid.items.insert(grid.items.end(), list.begin(), list.end());
    grid.start.push_back(static_cast<std::uint32_t>(grid.items.size()));
  }
  return grid;
}

// Entry of a ray into [lo, hi] along one axis: updates the interval [t_in, t_out] and the axis
// of entry. False when the ray misses the slab.
bool clip_slab(double o, double d, double lo, double hi, int axis, double& t_in, double& t_out, int& entry_axis) {
  if (d == 0.0) return o >= lo && o <= hi;
  double a = (lo - o) / d, b = (hi - o) / d;
  if (a > b) std::swap(a, b);
  if (a > t_in) t_in = a, entry_axis = axis;
  t_out = std::min(t_out, b);
  return t_in <= t_out;
}

// Ray against a yawed box; the origin inside the box counts as no hit (the sensor is never inside).
void hit_box(const Ray& ray, const Box& box, Hit& best) {
  const double c = std::cos(box.yaw), s = std::sin(box.yaw);
  const double px = ray.ox - box.cx, py = ray.oy - box.cy;
  const double lx = c * px + s * py, ly = -s * px + c * py;
  const double ldx = c * ray.dx + s * ray.dy, ldy = -s * ray.dx + c * ray.dy;
  double t_in = -kInf, t_out = kInf;
  int axis = -1;
  if (!clip_slab(lx, ldx, -box.hx, box.hx, 0, t_in, t_out, axis) ||
      !clip_slab(ly, ldy, -box.hy, box.hy, 1, t_in, t_out, axis) ||
      !clip_slab(ray.oz, ray.dz, box.z0, box.z1, 2, t_in, t_out, axis))
    return;
  if (t_in < 0.0 || t_in >= best.range) return;
  best.range = t_in;
  best.cos_incidence = std::fabs(axis == 0 ? ldx : axis == 1 ? ldy : ray.dz);
  best.object_id = box.object_id;
  best.kind = HitKind::kObject;
}

void hit_cylinder(const Ray& ray, const Cylinder& cyl, Hit& best) {
  const double px = ray.ox - cyl.cx, py = ray.oy - cyl.cy;
  const double r2 = cyl.radius * cyl.radius;
  if (px * px + py * py <= r2 && ray.oz >= cyl.z0 && ray.oz <= cyl.z1) return;  // origin inside
  auto take = [&](double t, double cos_incidence) {
    if (t >= 0.0 && t < best.range) {
      best.range = t, best.cos_incidence = cos_incidence, best.object_id = cyl.object_id;
      best.kind = HitKind::kObject;
    }
  };
  const double a = ray.dx * ray.dx + ray.dy * ray.dy;
  if (a > 0.0) {
    const double b = px * ray.dx + py * ray.dy;  // half of the usual b
    const double disc = b * b - a * (px * px + py * py - r2);
    if (disc >= 0.0) {
      const double t = (-b - std::sqrt(disc)) / a;
      const double z = ray.oz + t * ray.dz;
      if (z >= cyl.z0 && z <= cyl.z1) {
        const double nx = (px + t * ray.dx) / cyl.radius, ny = (py + t * ray.dy) / cyl.radius;
        take(t, std::fabs(nx * ray.dx + ny * ray.dy));
      }
    }
  }
  for (const double cap : {cyl.z0, cyl.z1}) {  // the caps, seen from below or above
    if (ray.dz == 0.0 || (cap == cyl.z1 && ray.oz < cap) || (cap == cyl.z0 && ray.oz > cap)) continue;
    const double t = (cap - ray.oz) / ray.dz;
    const double qx = px + t * ray.dx, qy = py + t * ray.dy;
    if (qx * qx + qy * qy <= r2) take(t, std::fabs(ray.dz));
  }
}

// A 2D DDA over square cells of size `cell` from t_start, visiting cells in ray order.
struct GridWalk {
  int ix, iy, step_x, step_y;
  double t_next_x, t_next_y, dt_x, dt_y;
  int last_axis = -1;  // axis crossed to enter the current cell (0 x, 1 y), -1 for the first

  GridWalk(const Ray& ray, double x0, double y0, double cell, double t_start) {
    const double px = ray.ox + t_start * ray.dx - x0, py = ray.oy + t_start * ray.dy - y0;
    // Nudge into the cell the ray is entering when it starts on a boundary.
    const double eps = 1e-9 * cell;
    ix = static_cast<int>(std::floor((px + (ray.dx > 0 ? eps : ray.dx < 0 ? -eps : 0)) / cell));
    iy = static_cast<int>(std::floor((py + (ray.dy > 0 ? eps : ray.dy < 0 ? -eps : 0)) / cell));
    step_x = ray.dx > 0 ? 1 : -1;
    step_y = ray.dy > 0 ? 1 : -1;
    dt_x = ray.dx != 0.0 ? cell / std::fabs(ray.dx) : kInf;
    dt_y = ray.dy != 0.0 ? cell / std::fabs(ray.dy) : kInf;
    t_next_x = ray.dx != 0.0 ? t_start + ((ix + (ray.dx > 0)) * cell - px) / ray.dx : kInf;
    t_next_y = ray.dy != 0.0 ? t_start + ((iy + (ray.dy > 0)) * cell - py) / ray.dy : kInf;
  }
  double t_exit() const { return std::min(t_next_x, t_next_y); }
  void advance() {
    if (t_next_x < t_next_y) {
      ix += step_x, t_next_x += dt_x, last_axis = 0;
    } else {
      iy += step_y, t_next_y += dt_y, last_axis = 1;
    }
  }
};

// Marches the ground cells of block (bx, by) between t_a and t_b; true when the ray ends there.
bool march_ground(const HeightField& g, const Ray& ray, int bx, int by, double t_a, double t_b, Hit& best) {
  const HeightFieldSpec& s = g.spec();
  const int n = g.block_cells();
  GridWalk walk(ray, s.x0, s.y0, s.resolution, t_a);
  walk.ix = std::clamp(walk.ix, bx * n, std::min(bx * n + n, s.nx) - 1);
  walk.iy = std::clamp(walk.iy, by * n, std::min(by * n + n, s.ny) - 1);
  double t = t_a;
  for (;;) {
    const double t_end = std::min(walk.t_exit(), t_b);
    const float surface = g.surface(walk.ix, walk.iy);
    const double z_a = ray.oz + t * ray.dz, z_b = ray.oz + t_end * ray.dz;
    if (!std::isnan(surface)) {
      if (z_a < surface) {  // entered below the top: the vertical side of this cell
        best = Hit{t, std::fabs(walk.last_axis == 0 ? ray.dx : walk.last_axis == 1 ? ray.dy : ray.dz), 0,
                   HitKind::kGround};
        return true;
      }
      if (z_b < surface) {
        best = Hit{(surface - ray.oz) / ray.dz, std::fabs(ray.dz), 0, HitKind::kGround};
        return true;
      }
    } else if (const float floor = g.void_floor(walk.ix, walk.iy); z_b < floor) {  // into water: absorbed
      best = Hit{z_a < floor ? t : (floor - ray.oz) / ray.dz, 0.0, 0, HitKind::kAbsorbed};
      return true;
    }
    if (t_end >= t_b) return false;
    t = t_end;
    walk.advance();
    if (walk.ix < bx * n || walk.ix >= std::min(bx * n + n, s.nx) || walk.iy < by * n ||
        walk.iy >= std::min(by * n + n, s.ny))
      return false;
  }
}

Hit cast_one(const HeightField& g, const std::vector<Box>& boxes, const std::vector<Cylinder>& cylinders,
             const ObjectGrid& objects, const Ray& ray, double max_range, std::vector<std::uint32_t>& seen,
             std::uint32_t stamp) {
  const HeightFieldSpec& s = g.spec();
  const double block = s.resolution * g.block_cells();
  // Clip the ray to the world's footprint: there is nothing outside the height field.
  double t_in = 0.0, t_out = max_range;
  int axis = -1;
  if (!clip_slab(ray.ox, ray.dx, s.x0, s.x0 + s.nx * s.resolution, 0, t_in, t_out, axis) ||
      !clip_slab(ray.oy, ray.dy, s.y0, s.y0 + s.ny * s.resolution, 1, t_in, t_out, axis))
    return Hit{};
  Hit best;
  best.range = kInf;
  GridWalk walk(ray, s.x0, s.y0, block, t_in);
  double t = t_in;
  while (t < t_out && t < best.range) {
    const int bx = walk.ix, by = walk.iy;
    if (bx < 0 || by < 0 || bx >= g.blocks_x() || by >= g.blocks_y()) break;
    const double t_end = std::min(walk.t_exit(), t_out);
    const std::size_t b = static_cast<std::size_t>(by) * g.blocks_x() + bx;
    for (std::uint32_t k = objects.start[b]; k < objects.start[b + 1]; ++k) {
      const std::uint32_t item = objects.items[k];
      if (seen[item] == stamp) continue;
      seen[item] = stamp;
      if (item < boxes.size()) hit_box(ray, boxes[item], best);
      else hit_cylinder(ray, cylinders[item - boxes.size()], best);
    }
    const double z_low = ray.oz + (ray.dz < 0 ? std::min(t_end, best.range) : t) * ray.dz;
    if (z_low <= g.block_max(bx, by) && march_ground(g, ray, bx, by, t, std::min(t_end, best.range), best)) break;
    t = t_end;
    walk.advance();
  }
  if (best.range > max_range) return Hit{};
  return best;
}

}  // namespace

HeightField::HeightField(const HeightFieldSpec& spec, std::vector<float> surface_heights,
                         std::vector<float> void_floors, int block_cells)
    : spec_(spec), surface_(std::move(surface_heights)), void_floor_(std::move(void_floors)),
      block_cells_(block_cells) {
  require(std::isfinite(spec.x0) && std::isfinite(spec.y0), "HeightField: origin must be finite");
  require(std::isfinite(spec.resolution) && spec.resolution > 0.0, "HeightField: resolution must be positive");
  require(spec.nx >= 1 && spec.ny >= 1, "HeightField: nx and ny must be at least 1");
  require(block_cells >= 1, "HeightField: block_cells must be at least 1");
  const std::size_t cells = static_cast<std::size_t>(spec.nx) * spec.ny;
  require(surface_.size() == cells && void_floor_.size() == cells,
          "HeightField: surface and void_floor need ny * nx = " + std::to_string(cells) + " values");
  for (std::size_t i = 0; i < cells; ++i) {
    require(!std::isinf(surface_[i]), "HeightField: surface heights must be finite or NaN (void)");
    require(!std::isnan(void_floor_[i]) && void_floor_[i] != std::numeric_limits<float>::infinity(),
            "HeightField: void_floor must be a number or -inf");
  }
  blocks_x_ = (spec.nx + block_cells - 1) / block_cells;
  blocks_y_ = (spec.ny + block_cells - 1) / block_cells;
  block_max_.assign(static_cast<std::size_t>(blocks_x_) * blocks_y_, -std::numeric_limits<float>::infinity());
  for (int iy = 0; iy < spec.ny; ++iy) {
    for (int ix = 0; ix < spec.nx; ++ix) {
      const float s = surface(ix, iy);
      const float top = std::isnan(s) ? void_floor(ix, iy) : s;
      float& m = block_max_[static_cast<std::size_t>(iy / block_cells) * blocks_x_ + ix / block_cells];
      m = std::max(m, top);
    }
  }
}

std::vector<Hit> cast_rays(const HeightField& ground, const std::vector<Box>& boxes,
                           const std::vector<Cylinder>& cylinders, const std::vector<Ray>& rays, double max_range) {
  require(std::isfinite(max_range) && max_range > 0.0, "cast_rays: max_range must be positive and finite");
  for (const Box& b : boxes)
    require(std::isfinite(b.cx + b.cy + b.yaw + b.hx + b.hy + b.z0 + b.z1) && b.hx > 0 && b.hy > 0 && b.z1 > b.z0,
            "cast_rays: a box has non-finite or empty extents");
  for (const Cylinder& c : cylinders)
    require(std::isfinite(c.cx + c.cy + c.radius + c.z0 + c.z1) && c.radius > 0 && c.z1 > c.z0,
            "cast_rays: a cylinder has non-finite or empty extents");
  for (const Ray& r : rays) {
    require(std::isfinite(r.ox + r.oy + r.oz + r.dx + r.dy + r.dz), "cast_rays: a ray is not finite");
    require(std::fabs(r.dx * r.dx + r.dy * r.dy + r.dz * r.dz - 1.0) < 1e-6, "cast_rays: ray directions must be unit");
  }
  const ObjectGrid objects = build_object_grid(ground, boxes, cylinders);
  std::vector<std::uint32_t> seen(boxes.size() + cylinders.size(), 0);
  std::vector<Hit> hits(rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i)
    hits[i] = cast_one(ground, boxes, cylinders, objects, rays[i], max_range, seen, static_cast<std::uint32_t>(i + 1));
  return hits;
}

}  // namespace cad
