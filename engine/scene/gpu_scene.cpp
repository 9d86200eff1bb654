#include "scene/gpu_scene.h"

#include "scene/light_table.h"

#include <chrono>
#include <cmath>
#include <cstring>

namespace rfpt {

static float luminance(const glm::vec3& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

// Mean linear value of an sRGB emissive texture, so a textured emitter's power is estimated right.
static glm::vec3 mean_texture_value(const Scene& scene, int slot) {
  if (slot == RFPT_NO_TEXTURE) return glm::vec3(1.0f);
  const Image& img = scene.images[scene.textures[slot].image];
  glm::dvec3 sum(0.0);
  size_t n = size_t(img.width) * img.height;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      double v = img.rgba8[i * 4 + c] / 255.0;
      sum[c] += v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
    }
  return glm::vec3(sum / double(std::max<size_t>(n, 1)));
}

EmitterTable build_emitter_table(const Scene& scene) { return build_emitter_table(scene, scene_geometry(scene)); }

// Whether every vertex normal of p is parallel to its triangle's face normal, on the side the
// shader turns it to (the face normal's): then the shading normal a hit interpolates is the
// geometric one (up to float rounding), and RFPT_GEOMETRY_FLAT_NORMALS lets the shader skip it.
// Degenerate triangles and zero or non-finite normals take the interpolating path.
static bool has_flat_normals(const SceneGeometry& geo, const Primitive& p) {
  const double max_sin = 1e-5;  // radians: far below what shading can show, far above float rounding
  for (uint32_t i = 0; i + 2 < p.index_count; i += 3) {
    const gpu::Vertex* v[3];
    for (int k = 0; k < 3; ++k) v[k] = &geo.vertices[p.vertex_offset + geo.indices[p.first_index + i + k]];
    glm::dvec3 a(v[0]->position_u), b(v[1]->position_u), c(v[2]->position_u);
    glm::dvec3 fn = glm::cross(b - a, c - a);
    double fl = glm::length(fn);
    if (!(fl > 0.0) || !std::isfinite(fl)) return false;
    fn /= fl;
    double side = 0.0;
    for (int k = 0; k < 3; ++k) {
      glm::dvec3 n(v[k]->normal_v);
      double nl = glm::length(n);
      if (!(nl > 0.0) || !std::isfinite(nl)) return false;
      n /= nl;
      double d = glm::dot(n, fn);
      if (glm::length(glm::cross(n, fn)) > max_sin || d * side < 0.0) return false;
      side = d;
    }
  }
  return true;
}

EmitterTable build_emitter_table(const Scene& scene, const SceneGeometry& geo) {
  EmitterTable t;
  std::vector<double> power;
  std::vector<std::vector<int8_t>> flat(geo.meshes.size());  // per mesh primitive, -1: not known yet
  for (const Instance& inst : geo.instances) {
    t.instance_geometry_base.push_back((uint32_t)t.geometries.size());
    float det = glm::determinant(glm::mat3(inst.transform));
    std::vector<int8_t>& mesh_flat = flat[inst.mesh];
    mesh_flat.resize(geo.meshes[inst.mesh].primitives.size(), -1);
    for (size_t pi = 0; pi < geo.meshes[inst.mesh].primitives.size(); ++pi) {
      const Primitive& p = geo.meshes[inst.mesh].primitives[pi];
      if (mesh_flat[pi] < 0) mesh_flat[pi] = has_flat_normals(geo, p) ? 1 : 0;
      gpu::GeometryInfo g{p.first_index, p.vertex_offset, p.material | (mesh_flat[pi] ? RFPT_GEOMETRY_FLAT_NORMALS : 0u), RFPT_NO_EMITTER};
      const gpu::Material& m = scene.materials[p.material];
      glm::vec3 e = glm::vec3(m.emission) * mean_texture_value(scene, m.emissive_tex);
      if (luminance(glm::vec3(m.emission)) > 0.0f) {
        g.emitter_offset = (uint32_t)t.triangles.size();
        for (uint32_t i = 0; i < p.index_count; i += 3) {
          gpu::EmissiveTriangle tri{};
          glm::vec3 w[3];
          glm::vec2 uv[3];
          for (int k = 0; k < 3; ++k) {
            const gpu::Vertex& v = geo.vertices[p.vertex_offset + geo.indices[p.first_index + i + k]];
            w[k] = glm::vec3(inst.transform * glm::vec4(glm::vec3(v.position_u), 1.0f));
            uv[k] = glm::vec2(v.position_u.w, v.normal_v.w);
          }
          double area = 0.5 * glm::length(glm::cross(glm::dvec3(w[1] - w[0]), glm::dvec3(w[2] - w[0])));
          if (!std::isfinite(area)) area = 0.0;
          tri.p0 = glm::vec4(w[0], (float)area);
          tri.p1 = glm::vec4(w[1], 0.0f);
          tri.p2 = glm::vec4(w[2], 0.0f);
          tri.uv01 = glm::vec4(uv[0], uv[1]);
          uint32_t mat_bits = p.material;
          float mat_f;
          std::memcpy(&mat_f, &mat_bits, 4);
          tri.uv2 = glm::vec4(uv[2], mat_f, det < 0.0f ? -1.0f : 1.0f);
          power.push_back(area * luminance(e) * (m.double_sided ? 2.0 : 1.0));
          t.triangles.push_back(tri);
        }
      }
      t.geometries.push_back(g);
    }
  }
  for (double p : power) t.total_power += p;
  double cdf = 0.0;
  for (size_t i = 0; i < t.triangles.size(); ++i) {
    double pmf = t.total_power > 0.0 ? power[i] / t.total_power : 0.0;
    cdf += pmf;
    t.triangles[i].p1.w = (float)pmf;
    t.triangles[i].p2.w = (float)cdf;
  }
  // The last non-zero entry closes the CDF at exactly 1 so the search never runs off the end.
  for (size_t i = t.triangles.size(); i-- > 0;)
    if (t.triangles[i].p1.w > 0.0f) {
      t.triangles[i].p2.w = 1.0f;
      for (size_t j = i + 1; j < t.triangles.size(); ++j) t.triangles[j].p2.w = 1.0f;
      break;
    }
  return t;
}

GpuScene::GpuScene(const vk::Context& ctx, const Scene& scene) : camera_(scene.camera) {
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  const VkBufferUsageFlags as_input = storage | VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_BIT_KHR |
                                      VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
  const BvhPrepOptions& prep = scene.bvh;
  build_stats_.options = prep;
  // The prepared geometry is what the BLASes, the geometry table and the emitter table are built
  // from, so primitive IDs and emitter offsets agree.
  SceneGeometry geo = prepare_geometry(scene, prep, &build_stats_.prep);
  vertices_ = vk::upload_vector(ctx, geo.vertices, as_input);
  // One padding word: the shader reads a triangle's indices as two 64-bit words (scene_indices3()).
  std::vector<uint32_t> padded_indices = geo.indices;
  padded_indices.push_back(0u);
  indices_ = vk::upload_vector(ctx, padded_indices, as_input);
  // Read through buffer references (gpu::SceneAddresses).
  const VkBufferUsageFlags addressed = storage | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
  materials_ = vk::upload_vector(ctx, scene.materials, addressed);

  EmitterTable table = build_emitter_table(scene, geo);
  geometries_ = vk::upload_vector(ctx, table.geometries, addressed);
  emitters_ = vk::upload_vector(ctx, table.triangles, addressed);
  auto split = [](VkDeviceAddress a) { return glm::uvec2(uint32_t(a), uint32_t(a >> 32)); };
  gpu::SceneAddresses addresses{};
  addresses.vertices_indices = glm::uvec4(split(vertices_.address()), split(indices_.address()));
  addresses.geometries_materials = glm::uvec4(split(geometries_.address()), split(materials_.address()));
  addresses.emitters = glm::uvec4(split(emitters_.address()), 0u, 0u);
  addresses_ = vk::upload_buffer(ctx, &addresses, sizeof(addresses), storage);
  emitter_count_ = table.total_power > 0.0 ? (uint32_t)table.triangles.size() : 0u;
  total_power_ = table.total_power;

  LightTable lights = build_light_table(scene, emitter_count_, total_power_);
  light_info_ = vk::upload_vector(ctx, std::vector<gpu::LightInfo>{lights.info}, storage);
  punctual_ = vk::upload_vector(ctx, lights.punctual, storage);
  env_texels_ = vk::upload_vector(ctx, lights.env_texels, storage);
  env_cdf_ = vk::upload_vector(ctx, lights.env_cdf, storage);
  features_ = scene.features();
  if (emitter_count_ == 0) features_ &= ~RFPT_FEATURE_EMISSIVE;
  if (lights.info.punctual_count == 0) features_ &= ~RFPT_FEATURE_PUNCTUAL;

  std::vector<gpu::TextureTransform> transforms;
  for (const TextureBinding& b : scene.textures) transforms.push_back({glm::vec4(b.row0, 0.0f), glm::vec4(b.row1, 0.0f)});

  auto t_blas = std::chrono::steady_clock::now();
  for (const Mesh& mesh : geo.meshes) {
    std::vector<vk::AccelerationStructure::TriangleGeometry> geoms;
    for (const Primitive& p : mesh.primitives) {
      bool opaque = scene.materials[p.material].alpha_mode == RFPT_ALPHA_OPAQUE;
      geoms.push_back({vertices_.address() + VkDeviceSize(p.vertex_offset) * sizeof(gpu::Vertex), sizeof(gpu::Vertex),
                       p.vertex_count - 1, indices_.address() + VkDeviceSize(p.first_index) * sizeof(uint32_t),
                       p.index_count / 3, opaque});
    }
    if (geoms.empty()) {
      blas_.emplace_back();
      continue;
    }
    vk::AccelerationStructure::BuildInfo bi;
    blas_.push_back(vk::AccelerationStructure::build_blas(ctx, geoms, prep.compact, &bi));
    build_stats_.blas_count++;
    build_stats_.blas_bytes += bi.size;
    build_stats_.blas_compacted_bytes += bi.compacted_size;
    build_stats_.blas_scratch_bytes = std::max(build_stats_.blas_scratch_bytes, bi.scratch_size);
  }
  build_stats_.blas_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_blas).count();
  auto t_tlas = std::chrono::steady_clock::now();
  std::vector<VkAccelerationStructureInstanceKHR> instances;
  for (size_t i = 0; i < geo.instances.size(); ++i) {
    const Instance& inst = geo.instances[i];
    VkAccelerationStructureInstanceKHR vi{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) vi.transform.matrix[r][c] = inst.transform[c][r];
    vi.instanceCustomIndex = table.instance_geometry_base[i];
    vi.mask = 0xff;
    vi.instanceShaderBindingTableRecordOffset = 0;
    // Culling is decided in the shader (emission is one-sided, shading is two-sided).
    vi.flags = VK_GEOMETRY_INSTANCE_TRIANGLE_FACING_CULL_DISABLE_BIT_KHR;
    vi.accelerationStructureReference = blas_[inst.mesh].address();
    instances.push_back(vi);
  }
  vk::AccelerationStructure::BuildInfo ti;
  tlas_ = vk::AccelerationStructure::build_tlas(ctx, instances, prep.compact, &ti);
  build_stats_.tlas_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_tlas).count();
  build_stats_.tlas_bytes = ti.size;
  build_stats_.tlas_compacted_bytes = ti.compacted_size;
  build_stats_.instances = instances.size();
  build_stats_.triangles = build_stats_.prep.triangles_out;
  build_stats_.geometry_bytes = geo.vertices.size() * sizeof(gpu::Vertex) + geo.indices.size() * sizeof(uint32_t);

  for (int i = 0; i < 8; ++i) samplers_.push_back(vk::make_sampler(ctx, i & 1, i & 2, i & 4));
  for (const TextureBinding& b : scene.textures) {
    const Image& img = scene.images[b.image];
    textures_.emplace_back(ctx, img.width, img.height, img.rgba8.data(), b.srgb);
    texture_infos_.push_back({samplers_[(b.repeat_u ? 1 : 0) + (b.repeat_v ? 2 : 0) + (b.nearest ? 4 : 0)].get(), textures_.back().view(),
                              VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL});
  }
  texture_transforms_ = vk::upload_vector(ctx, transforms, storage);
  if (textures_.empty()) {
    const uint8_t white[4] = {255, 255, 255, 255};
    textures_.emplace_back(ctx, 1, 1, white, false);
    texture_infos_.push_back({samplers_[3].get(), textures_.back().view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL});
  }
}

}  // namespace rfpt
