#include "scene/gpu_scene.h"

#include "scene/light_table.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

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

EmitterSource emitter_source(const Scene& scene, const SceneGeometry& geo) {
  EmitterSource src;
  src.meshes.resize(geo.meshes.size());
  std::vector<bool> used(geo.meshes.size(), false);
  for (const Instance& inst : geo.instances) used[inst.mesh] = true;
  for (size_t mi = 0; mi < geo.meshes.size(); ++mi) {
    if (!used[mi]) continue;
    for (const Primitive& p : geo.meshes[mi].primitives) {
      EmitterSource::Primitive sp;
      sp.info = {p.first_index, p.vertex_offset, p.material | (has_flat_normals(geo, p) ? RFPT_GEOMETRY_FLAT_NORMALS : 0u), RFPT_NO_EMITTER};
      const gpu::Material& m = scene.materials[p.material];
      sp.emissive = luminance(glm::vec3(m.emission)) > 0.0f;
      if (sp.emissive) {
        sp.luminance = luminance(glm::vec3(m.emission) * mean_texture_value(scene, m.emissive_tex));
        sp.sides = m.double_sided ? 2.0 : 1.0;
        for (uint32_t i = 0; i < p.index_count; ++i) {
          const gpu::Vertex& v = geo.vertices[p.vertex_offset + geo.indices[p.first_index + i]];
          sp.positions.push_back(glm::vec3(v.position_u));
          sp.uvs.push_back(glm::vec2(v.position_u.w, v.normal_v.w));
        }
      }
      src.meshes[mi].push_back(std::move(sp));
    }
  }
  return src;
}

EmitterTable build_emitter_table(const Scene& scene, const SceneGeometry& geo) {
  return build_emitter_table(emitter_source(scene, geo), geo.instances);
}

EmitterTable build_emitter_table(const EmitterSource& src, const std::vector<Instance>& instances) {
  EmitterTable t;
  std::vector<double> power;
  for (const Instance& inst : instances) {
    t.instance_geometry_base.push_back((uint32_t)t.geometries.size());
    float det = glm::determinant(glm::mat3(inst.transform));
    for (const EmitterSource::Primitive& p : src.meshes.at(inst.mesh)) {
      gpu::GeometryInfo g = p.info;
      if (p.emissive) {
        g.emitter_offset = (uint32_t)t.triangles.size();
        uint32_t mat_bits = p.info.material & RFPT_GEOMETRY_MATERIAL_MASK;
        float mat_f;
        std::memcpy(&mat_f, &mat_bits, 4);
        for (size_t i = 0; i + 2 < p.positions.size(); i += 3) {
          gpu::EmissiveTriangle tri{};
          glm::vec3 w[3];
          for (int k = 0; k < 3; ++k) w[k] = glm::vec3(inst.transform * glm::vec4(p.positions[i + k], 1.0f));
          double area = 0.5 * glm::length(glm::cross(glm::dvec3(w[1] - w[0]), glm::dvec3(w[2] - w[0])));
          if (!std::isfinite(area)) area = 0.0;
          tri.p0 = glm::vec4(w[0], (float)area);
          tri.p1 = glm::vec4(w[1], 0.0f);
          tri.p2 = glm::vec4(w[2], 0.0f);
          tri.uv01 = glm::vec4(p.uvs[i], p.uvs[i + 1]);
          tri.uv2 = glm::vec4(p.uvs[i + 2], mat_f, det < 0.0f ? -1.0f : 1.0f);
          power.push_back(area * p.luminance * p.sides);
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

// The scene's RFPT_FEATURE_* bits less those of lights that turned out to have no power.
static uint32_t device_features(const Scene& scene, uint32_t emitter_count, const LightTable& lights) {
  uint32_t f = scene.features();
  if (emitter_count == 0) f &= ~RFPT_FEATURE_EMISSIVE;
  if (lights.info.punctual_count == 0) f &= ~RFPT_FEATURE_PUNCTUAL;
  return f;
}

static std::vector<VkAccelerationStructureInstanceKHR> tlas_instances(const std::vector<Instance>& instances, const EmitterTable& table,
                                                                      const std::vector<vk::AccelerationStructure>& blas) {
  std::vector<VkAccelerationStructureInstanceKHR> out;
  for (size_t i = 0; i < instances.size(); ++i) {
    const Instance& inst = instances[i];
    VkAccelerationStructureInstanceKHR vi{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) vi.transform.matrix[r][c] = inst.transform[c][r];
    vi.instanceCustomIndex = table.instance_geometry_base[i];
    vi.mask = 0xff;
    vi.instanceShaderBindingTableRecordOffset = 0;
    // Culling is decided in the shader (emission is one-sided, shading is two-sided).
    vi.flags = VK_GEOMETRY_INSTANCE_TRIANGLE_FACING_CULL_DISABLE_BIT_KHR;
    vi.accelerationStructureReference = blas[inst.mesh].address();
    out.push_back(vi);
  }
  return out;
}

GpuScene::GpuScene(const vk::Context& ctx, const Scene& scene) : camera_(scene.camera), ctx_(&ctx) {
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  const VkBufferUsageFlags as_input = storage | VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_BIT_KHR |
                                      VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
  BvhPrepOptions prep = scene.bvh;
  // The deform pass writes posed vertices where the scene keeps the rest ones: no lever may move
  // or bake them (ordering and separation keep every primitive's vertex range).
  if (!scene.deformations.empty()) prep.flatten = prep.split = false;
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

  // Deforming meshes: posed from their rest vertices before any BLAS is built over them.
  auto deformation_at = [&](uint32_t vertex) -> const Deformation* {
    for (const Deformation& d : scene.deformations)
      if (vertex >= d.first_vertex && vertex - d.first_vertex < d.vertex_count) return &d;
    return nullptr;
  };
  deform_ = DeformPass(ctx, scene, vertices_);
  if (!deform_.empty()) {
    deform_.set_pose(scene);
    vk::submit_now(ctx, [&](VkCommandBuffer cmd) { deform_.record(cmd, ctx.shader_stages()); });
  }

  emitter_source_ = emitter_source(scene, geo);
  // A deforming primitive is shaded flat only if the file gave it no normals: its rest shape's
  // flatness says nothing about its poses.
  for (size_t mi = 0; mi < emitter_source_.meshes.size(); ++mi)
    for (size_t k = 0; k < emitter_source_.meshes[mi].size(); ++k) {
      const Primitive& p = geo.meshes[mi].primitives[k];
      const Deformation* d = deformation_at(p.vertex_offset);
      if (!d) continue;
      const std::vector<Primitive>& own = scene.meshes[scene.instances[d->instance].mesh].primitives;
      bool flat = false;
      for (size_t j = 0; j < own.size(); ++j)
        if (own[j].vertex_offset == p.vertex_offset) flat = d->flat_primitive.at(j) != 0;
      uint32_t& material = emitter_source_.meshes[mi][k].info.material;
      material = (material & ~RFPT_GEOMETRY_FLAT_NORMALS) | (flat ? RFPT_GEOMETRY_FLAT_NORMALS : 0u);
    }
  EmitterTable table = build_emitter_table(emitter_source_, geo.instances);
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
  features_ = device_features(scene, emitter_count_, lights);
  punctual_count_ = scene.punctual_lights.size();

  std::vector<gpu::TextureTransform> transforms;
  for (const TextureBinding& b : scene.textures) transforms.push_back({glm::vec4(b.row0, 0.0f), glm::vec4(b.row1, 0.0f)});

  auto t_blas = std::chrono::steady_clock::now();
  VkDeviceSize refit_scratch = 0;
  for (const Mesh& mesh : geo.meshes) {
    std::vector<vk::AccelerationStructure::TriangleGeometry> geoms;
    bool deforming = false;
    for (const Primitive& p : mesh.primitives) {
      deforming = deforming || deformation_at(p.vertex_offset) != nullptr;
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
    if (deforming) refit_blas_.push_back(uint32_t(blas_.size()));
    blas_.push_back(vk::AccelerationStructure::build_blas(ctx, geoms, prep.compact, &bi, deforming));
    if (deforming) refit_scratch = std::max(refit_scratch, blas_.back().refit_scratch_size());
    build_stats_.blas_count++;
    build_stats_.blas_bytes += bi.size;
    build_stats_.blas_compacted_bytes += bi.compacted_size;
    build_stats_.blas_scratch_bytes = std::max(build_stats_.blas_scratch_bytes, bi.scratch_size);
  }
  build_stats_.blas_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_blas).count();
  if (!refit_blas_.empty())
    refit_scratch_ = vk::Buffer(ctx, refit_scratch + ctx.min_as_scratch_alignment(),
                                VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT, false);
  auto t_tlas = std::chrono::steady_clock::now();
  std::vector<VkAccelerationStructureInstanceKHR> instances = tlas_instances(geo.instances, table, blas_);
  vk::AccelerationStructure::BuildInfo ti;
  tlas_ = vk::AccelerationStructure::build_tlas(ctx, instances, prep.compact, &ti);
  build_stats_.tlas_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_tlas).count();
  build_stats_.tlas_bytes = ti.size;
  build_stats_.tlas_compacted_bytes = ti.compacted_size;
  build_stats_.instances = instances.size();
  build_stats_.triangles = build_stats_.prep.triangles_out;
  build_stats_.geometry_bytes = geo.vertices.size() * sizeof(gpu::Vertex) + geo.indices.size() * sizeof(uint32_t);
  plan_ = std::move(geo.plan);
  for (const Instance& inst : scene.instances) instance_meshes_.push_back(inst.mesh);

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

void GpuScene::deform(const Scene& scene) {
  using clock = std::chrono::steady_clock;
  const vk::Context& ctx = *ctx_;
  deform_.set_pose(scene);
  auto t0 = clock::now();
  vk::submit_now(ctx, [&](VkCommandBuffer cmd) { deform_.record(cmd, ctx.shader_stages()); });
  auto t1 = clock::now();
  const VkDeviceSize align = ctx.min_as_scratch_alignment();
  const VkDeviceAddress scratch = (refit_scratch_.address() + align - 1) / align * align;
  vk::submit_now(ctx, [&](VkCommandBuffer cmd) {
    for (uint32_t b : refit_blas_) {
      blas_[b].record_refit(ctx, cmd, scratch);
      // The next refit reuses the scratch; the TLAS build and the shaders read the result.
      vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR,
                         VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR | VK_ACCESS_ACCELERATION_STRUCTURE_READ_BIT_KHR,
                         VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR | ctx.shader_stages(),
                         VK_ACCESS_ACCELERATION_STRUCTURE_READ_BIT_KHR | VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR);
    }
  });
  auto t2 = clock::now();
  deform_timing_.deform_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  deform_timing_.refit_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  deform_timing_.refits = refit_blas_.size();
}

namespace {
// Copies into device-local buffers through one staging buffer, in one submit.
struct BufferWrite {
  const vk::Buffer* dst;
  const void* data;
  VkDeviceSize bytes;
};
void write_buffers(const vk::Context& ctx, const std::vector<BufferWrite>& writes) {
  VkDeviceSize total = 0;
  for (const BufferWrite& w : writes) {
    if (w.bytes > w.dst->size()) throw std::logic_error("GpuScene::update: " + std::to_string(w.bytes) + " bytes for a buffer of " + std::to_string(w.dst->size()));
    total += w.bytes;
  }
  if (total == 0) return;
  vk::Buffer staging(ctx, total, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
  VkDeviceSize offset = 0;
  for (const BufferWrite& w : writes) {
    std::memcpy(static_cast<uint8_t*>(staging.mapped()) + offset, w.data, w.bytes);
    offset += w.bytes;
  }
  vk::submit_now(ctx, [&](VkCommandBuffer cmd) {
    VkDeviceSize from = 0;
    for (const BufferWrite& w : writes) {
      if (w.bytes == 0) continue;
      VkBufferCopy region{from, 0, w.bytes};
      vkCmdCopyBuffer(cmd, staging.get(), w.dst->get(), 1, &region);
      from += w.bytes;
    }
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT,
                       VK_ACCESS_MEMORY_READ_BIT);
  });
}
}  // namespace

void GpuScene::update(const Scene& scene) {
  // Everything is computed and checked before anything is written: a refused update changes nothing.
  const std::string what = "GpuScene::update (" + scene.source + "): ";
  if (scene.instances.size() != instance_meshes_.size())
    throw std::logic_error(what + std::to_string(scene.instances.size()) + " instances, but the GpuScene was built from " +
                           std::to_string(instance_meshes_.size()));
  for (size_t i = 0; i < instance_meshes_.size(); ++i)
    if (scene.instances[i].mesh != instance_meshes_[i])
      throw std::logic_error(what + "instance " + std::to_string(i) + " shows mesh " + std::to_string(scene.instances[i].mesh) + ", built with mesh " +
                             std::to_string(instance_meshes_[i]));
  if (scene.punctual_lights.size() != punctual_count_)
    throw std::logic_error(what + std::to_string(scene.punctual_lights.size()) + " punctual lights, but the GpuScene was built with " +
                           std::to_string(punctual_count_));
  for (size_t k = 0; k < plan_.baked.size(); ++k) {
    const Instance& inst = scene.instances[plan_.baked[k]];
    if (inst.transform == plan_.baked_transforms[k]) continue;
    std::string node = inst.node >= 0 && size_t(inst.node) < scene.nodes.size() ? "node '" + scene.nodes[inst.node].name + "', " : "";
    throw std::logic_error(what + "instance " + std::to_string(plan_.baked[k]) + " (" + node + "mesh '" + scene.meshes[inst.mesh].name +
                           "') moved, but the flatten lever baked it into world space: build a new GpuScene to move it");
  }

  std::vector<Instance> instances = place_instances(plan_, scene, nullptr);
  EmitterTable table = build_emitter_table(emitter_source_, instances);
  const uint32_t emitter_count = table.total_power > 0.0 ? (uint32_t)table.triangles.size() : 0u;
  LightTable lights = build_light_table(scene, emitter_count, table.total_power);
  const uint32_t features = device_features(scene, emitter_count, lights);
  if (features != features_) {
    char bits[64];
    std::snprintf(bits, sizeof bits, "0x%x, and the moved scene needs 0x%x", features_, features);
    throw std::logic_error(what + "the shaders were specialised for features " + bits + " (a light's power went to or from zero): build a new GpuScene");
  }
  std::vector<VkAccelerationStructureInstanceKHR> records = tlas_instances(instances, table, blas_);

  const vk::Context& ctx = *ctx_;
  ctx.wait_idle();  // a frame in flight reads the tables, the vertices and the acceleration structures
  if (!deform_.empty()) deform(scene);
  write_buffers(ctx, {{&geometries_, table.geometries.data(), table.geometries.size() * sizeof(gpu::GeometryInfo)},
                      {&emitters_, table.triangles.data(), table.triangles.size() * sizeof(gpu::EmissiveTriangle)},
                      {&light_info_, &lights.info, sizeof(gpu::LightInfo)},
                      {&punctual_, lights.punctual.data(), lights.punctual.size() * sizeof(gpu::PunctualLight)}});
  tlas_.rebuild_tlas(ctx, records);
  emitter_count_ = emitter_count;
  total_power_ = table.total_power;
  camera_ = scene.camera;
  ++version_;
}

}  // namespace rfpt
