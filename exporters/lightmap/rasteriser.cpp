// The rasteriser: each object's faces laid over its lightmap's texels, every touched texel the
// solution's radiosity_at at its centre, then dilation of the empty texels.
#include "exporters/lightmap/rasteriser.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "exporters/lightmap/uv_geometry.h"

namespace penumbra::lightmaps {
namespace {

struct TexelTriangle {
  int patch;
  Triangle2 texel;                 // corners in texel units: x = u * width, y = v * height
  std::array<Vec3, 3> surface;     // the same corners on the patch
};

Vec3 barycentric(const Triangle2& t, const Vec2& p) {
  const double area = cross2(t[1] - t[0], t[2] - t[0]);
  const double b1 = cross2(p - t[0], t[2] - t[0]) / area;
  const double b2 = cross2(t[1] - t[0], p - t[0]) / area;
  return {1 - b1 - b2, b1, b2};
}

Vec2 closest_point_on_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double length_squared = glm::dot(ab, ab);
  const double s = length_squared > 0 ? std::clamp(glm::dot(p - a, ab) / length_squared, 0.0, 1.0) : 0.0;
  return a + s * ab;
}

// Conservative rasterisation: the texel square [x,x+1]x[y,y+1] shares area with the triangle.
bool texel_touches(const Triangle2& t, int x, int y) {
  const Triangle2 lower{Vec2(x, y), Vec2(x + 1, y), Vec2(x + 1, y + 1)};
  const Triangle2 upper{Vec2(x, y), Vec2(x + 1, y + 1), Vec2(x, y + 1)};
  return triangles_overlap(t, lower, 1e-9) || triangles_overlap(t, upper, 1e-9);
}

}  // namespace

LightmapImage render_object(const Solution& solution, const LightmapAtlas& atlas, const ObjectLightmap& lightmap,
                            PhaseCounter& rows) {
  const Scene& scene = *solution.scene;
  const int width = lightmap.width, height = lightmap.height;
  const Vec2 image(width, height);
  std::vector<TexelTriangle> triangles;
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    const Patch& patch = scene.patches[p];
    if (patch.object != lightmap.object) continue;
    for (int half = 0; half < triangle_count(patch); ++half) {
      const std::array<int, 3> c = triangle_corners(half);
      TexelTriangle t{static_cast<int>(p), {}, {}};
      for (int k = 0; k < 3; ++k) {
        t.texel[k] = atlas.patch_uv[p][c[k]] * image;
        t.surface[k] = patch.corners[c[k]];
      }
      if (std::abs(signed_area(t.texel)) > 0) triangles.push_back(t);
    }
  }

  // Which triangles touch each texel, as compressed rows: texel i has entries [begin[i], begin[i+1]).
  const std::size_t texel_count = static_cast<std::size_t>(width) * height;
  std::vector<std::size_t> begin(texel_count + 1, 0);
  std::vector<int> touching;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::size_t> cursor;
    if (pass == 1) {
      std::partial_sum(begin.begin(), begin.end(), begin.begin());
      touching.resize(begin.back());
      cursor.assign(begin.begin(), begin.end() - 1);
    }
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      const Box2 box = bounds_of(triangles[t].texel);
      const int x0 = std::clamp(static_cast<int>(std::floor(box.min.x)), 0, width - 1);
      const int y0 = std::clamp(static_cast<int>(std::floor(box.min.y)), 0, height - 1);
      const int x1 = std::clamp(static_cast<int>(std::ceil(box.max.x)) - 1, 0, width - 1);
      const int y1 = std::clamp(static_cast<int>(std::ceil(box.max.y)) - 1, 0, height - 1);
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          if (!texel_touches(triangles[t].texel, x, y)) continue;
          const std::size_t i = static_cast<std::size_t>(y) * width + x;
          if (pass == 0) {
            ++begin[i + 1];
          } else {
            touching[cursor[i]++] = static_cast<int>(t);
          }
        }
      }
    }
  }

  // A texel is read at its centre where it lies on a triangle, or at the nearest point of the
  // triangles that touch the texel when it lies outside them all. One gathered point a texel, as
  // Cycles bakes: a box filter of nine cost nine times the shadow rays and changed smooth texels by
  // under a percent.
  auto sample = [&](std::size_t texel, const Vec2& point) {
    const TexelTriangle* nearest = nullptr;
    Vec2 nearest_point{0.0};
    double nearest_distance = std::numeric_limits<double>::infinity();
    for (std::size_t k = begin[texel]; k < begin[texel + 1]; ++k) {
      const TexelTriangle& t = triangles[touching[k]];
      const Vec3 weights = barycentric(t.texel, point);
      if (weights.x >= -1e-12 && weights.y >= -1e-12 && weights.z >= -1e-12) {
        nearest = &t;
        nearest_point = point;
        break;
      }
      for (int e = 0; e < 3; ++e) {
        const Vec2 q = closest_point_on_segment(point, t.texel[e], t.texel[(e + 1) % 3]);
        const double distance = glm::length(q - point);
        if (distance < nearest_distance) {
          nearest_distance = distance;
          nearest = &t;
          nearest_point = q;
        }
      }
    }
    const Vec3 w = glm::clamp(barycentric(nearest->texel, nearest_point), 0.0, 1.0);
    const Vec3 surface_point = (w.x * nearest->surface[0] + w.y * nearest->surface[1] + w.z * nearest->surface[2]) /
                               (w.x + w.y + w.z);
    return solution.radiosity_at(nearest->patch, surface_point);
  };

  LightmapImage result;
  result.width = width;
  result.height = height;
  result.texels.assign(texel_count, Rgb(0.0));
  result.covered.assign(texel_count, 0);
  // Each texel depends on nothing but the solution, so any split of the rows gives the same bits.
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& block) {
    for (int y = block.begin(); y < block.end(); ++y) {
      for (int x = 0; x < width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * width + x;
        if (begin[i] == begin[i + 1]) continue;
        result.texels[i] = sample(i, Vec2(x + 0.5, y + 0.5));
        result.covered[i] = 1;
      }
    }
    rows.add(block.size());
  });
  return result;
}

void dilate(LightmapImage& image, int rings, const Rgb& mean) {
  const int width = image.width, height = image.height;
  std::vector<std::uint8_t> filled = image.covered;
  for (int ring = 0; ring < rings; ++ring) {
    std::vector<std::uint8_t> next = filled;
    bool grew = false;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * width + x;
        if (filled[i]) continue;
        Rgb sum{0.0};
        int count = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = x + dx, ny = y + dy;
            if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
            const std::size_t n = static_cast<std::size_t>(ny) * width + nx;
            if (!filled[n]) continue;
            sum += image.texels[n];
            ++count;
          }
        }
        if (count == 0) continue;
        image.texels[i] = sum / double(count);
        next[i] = 1;
        grew = true;
      }
    }
    filled.swap(next);
    if (!grew) break;
  }
  for (std::size_t i = 0; i < filled.size(); ++i) {
    if (!filled[i]) image.texels[i] = mean;
  }
}

}  // namespace penumbra::lightmaps
