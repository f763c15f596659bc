#include "synth/render.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace sg3d::synth {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;

float Hash(int x, int y, int z) {
  uint32_t h = static_cast<uint32_t>(x) * 73856093u ^ static_cast<uint32_t>(y) * 19349663u ^
               static_cast<uint32_t>(z) * 83492791u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return static_cast<float>(h & 0xffffff) / 16777216.0f;
}

// Trilinear value noise in [0, 1) with unit lattice spacing.
float ValueNoise(const Vector3d& p) {
  const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y())),
            z = static_cast<int>(std::floor(p.z()));
  const float fx = static_cast<float>(p.x() - x), fy = static_cast<float>(p.y() - y),
              fz = static_cast<float>(p.z() - z);
  auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float c00 = lerp(Hash(x, y, z), Hash(x + 1, y, z), fx);
  const float c10 = lerp(Hash(x, y + 1, z), Hash(x + 1, y + 1, z), fx);
  const float c01 = lerp(Hash(x, y, z + 1), Hash(x + 1, y, z + 1), fx);
  const float c11 = lerp(Hash(x, y + 1, z + 1), Hash(x + 1, y + 1, z + 1), fx);
  return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
}

float Fract(double v) { return static_cast<float>(v - std::floor(v)); }

// A flat drawing of a potted plant: the picture that detectors may mistake for one.
Vector3f PictureColor(const Material& m, const Vector3d& p) {
  const Vector3d d = p - m.picture_origin;
  const double s = d.dot(m.picture_u) / m.picture_u.squaredNorm();
  const double t = d.dot(m.picture_v) / m.picture_v.squaredNorm();
  const double fx = (s - 0.5) / 0.22, fy = (t - 0.62) / 0.28;
  if (fx * fx + fy * fy < 1.0) {
    return Vector3f(0.18f, 0.5f, 0.2f) * (0.7f + 0.5f * ValueNoise(p * 60.0));
  }
  const double half = 0.08 + 0.06 * (t - 0.1) / 0.25;
  if (t > 0.1 && t < 0.36 && std::abs(s - 0.5) < half) return {0.7f, 0.36f, 0.2f};
  return m.rgb * (0.9f + 0.1f * ValueNoise(p * 8.0));
}

Vector3f Albedo(const Material& m, const Vector3d& p) {
  const double k = 1.0 / m.scale;
  switch (m.texture) {
    case Texture::kPlain:
      return m.rgb;
    case Texture::kWood: {
      const double grain =
          (p.x() * 0.9 + p.y() * 0.5 + p.z() * 0.3) * k + 1.5 * ValueNoise(p * (3.0 * k));
      return m.rgb * (0.82f + 0.18f * static_cast<float>(std::sin(2 * M_PI * grain)));
    }
    case Texture::kTiles: {
      const float u = Fract(p.x() * k), v = Fract(p.y() * k), w = Fract(p.z() * k);
      const bool grout = std::min({u, v, w}) < 0.04f;
      const bool odd =
          (static_cast<int>(std::floor(p.x() * k)) + static_cast<int>(std::floor(p.y() * k))) & 1;
      return grout ? m.rgb * 0.55f : m.rgb * (odd ? 0.95f : 1.0f);
    }
    case Texture::kFabric:
      return m.rgb * (0.85f + 0.3f * ValueNoise(p * k));
    case Texture::kNoise:
      return m.rgb * (0.93f + 0.1f * ValueNoise(p * (4.0 * k)));
    case Texture::kLeaves:
      return m.rgb * (0.5f + 0.9f * ValueNoise(p * k));
    case Texture::kScreen: {
      const float band = 0.5f + 0.5f * static_cast<float>(std::sin(p.z() * 25.0 + p.x() * 9.0));
      return m.rgb * (0.6f + 0.8f * band * ValueNoise(p * 12.0));
    }
    case Texture::kPicture:
      return PictureColor(m, p);
  }
  return m.rgb;
}

struct Shaded {
  Vector3f rgb = Vector3f::Zero();
  Vector3d point, normal;
};

Shaded Shade(const Building& b, const Ray& ray, const RayHit& hit) {
  Shaded out;
  if (hit.face == kInvalidFace) {
    out.rgb = Vector3f(0.05f, 0.05f, 0.06f);
    return out;
  }
  const Mesh& mesh = b.builder.mesh();
  const FaceTag& tag = b.builder.tags()[hit.face];
  const Material& m = b.builder.materials()[tag.material];
  const Vector3d dir = ray.direction.cast<double>();
  out.point = ray.origin.cast<double>() + hit.t * dir;
  out.normal = mesh.FaceCross(hit.face).normalized();
  if (out.normal.dot(dir) > 0) out.normal = -out.normal;
  const Vector3d to_light = b.lights[tag.room - 1] - out.point;
  const double dist2 = to_light.squaredNorm();
  const double diffuse = std::max(0.0, out.normal.dot(to_light) / std::sqrt(dist2));
  const double falloff = 1.0 / (1.0 + 0.04 * dist2);
  const float light = static_cast<float>(0.32 + 0.85 * diffuse * falloff);
  out.rgb = Albedo(m, out.point) * light;
  return out;
}

}  // namespace

ImageRender RenderImage(const Building& b, const RaycastScene& scene, const Pose& pose,
                        const CameraModel& model) {
  ImageRender out;
  out.width = model.width();
  out.height = model.height();
  std::vector<RayHit> hits(static_cast<size_t>(out.width) * out.height);
  scene.FirstHitsImage(pose, model, hits.data());
  const auto& tags = b.builder.tags();
  const Eigen::Matrix3d r = pose.rotation.toRotationMatrix();
  // The ray of pixel i, as FirstHitsImage cast it (unit direction, so t is the distance).
  auto ray_of = [&](size_t i) {
    Ray ray;
    ray.origin = pose.position.cast<float>();
    ray.direction = (r * model.PixelToRay(i % out.width + 0.5, i / out.width + 0.5)).cast<float>();
    return ray;
  };

  // Mirrors: one reflected ray each.
  std::vector<size_t> mirror_pixels;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (hits[i].face != kInvalidFace && tags[hits[i].face].kind == SurfaceKind::kMirror) {
      mirror_pixels.push_back(i);
    }
  }
  std::vector<Ray> bounce(mirror_pixels.size());
  for (size_t k = 0; k < mirror_pixels.size(); ++k) {
    const size_t i = mirror_pixels[k];
    const Ray ray = ray_of(i);
    const Vector3d d = ray.direction.cast<double>().normalized();
    Vector3d n = b.builder.mesh().FaceCross(hits[i].face).normalized();
    if (n.dot(d) > 0) n = -n;
    const Vector3d p = ray.origin.cast<double>() + hits[i].t * ray.direction.cast<double>();
    bounce[k].origin = (p + 1e-3 * n).cast<float>();
    bounce[k].direction = (d - 2.0 * d.dot(n) * n).cast<float>();
  }
  const std::vector<RayHit> bounce_hits = scene.FirstHits(bounce);
  std::vector<int> bounce_of(hits.size(), -1);
  for (size_t k = 0; k < mirror_pixels.size(); ++k)
    bounce_of[mirror_pixels[k]] = static_cast<int>(k);

  out.bgr.resize(hits.size() * 3);
  out.instances.assign(hits.size(), 0);
  if (model.is_pinhole()) out.depth.assign(hits.size(), 0.0f);
  tbb::parallel_for(size_t{0}, hits.size(), [&](size_t i) {
    Vector3f rgb;
    if (bounce_of[i] >= 0) {
      const int k = bounce_of[i];
      rgb = Shade(b, bounce[k], bounce_hits[k]).rgb * 0.85f + Vector3f(0.03f, 0.035f, 0.04f);
    } else {
      rgb = Shade(b, ray_of(i), hits[i]).rgb;
      if (hits[i].face != kInvalidFace) out.instances[i] = tags[hits[i].face].object;
    }
    if (!out.depth.empty() && hits[i].face != kInvalidFace) {
      // t is the distance along the unit ray; its camera-frame z is the depth.
      out.depth[i] = static_cast<float>(
          hits[i].t * model.PixelToRay(i % out.width + 0.5, i / out.width + 0.5).z());
    }
    for (int c = 0; c < 3; ++c) {
      const float v = std::clamp(rgb[2 - c], 0.0f, 1.0f);
      out.bgr[3 * i + c] = static_cast<uint8_t>(std::lround(255.0f * std::pow(v, 1.0f / 1.6f)));
    }
  });
  return out;
}

}  // namespace sg3d::synth
