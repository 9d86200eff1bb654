// One header for C++ and GLSL: every GPU-visible struct, binding and workgroup size lives here so
// host and device cannot drift. Layouts are std430 with vec4-aligned members only; the C++ side
// static_asserts the sizes.
#ifndef RFPT_SHARED_H
#define RFPT_SHARED_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
namespace rfpt::gpu {
using vec2 = glm::vec2;
using vec4 = glm::vec4;
using uvec4 = glm::uvec4;
using uint = uint32_t;
#endif

#define RFPT_WORKGROUP_X 8
#define RFPT_WORKGROUP_Y 8
#define RFPT_TEST_WORKGROUP 64

// Descriptor set 0 of the path tracing pass, the same for both trace backends (path_trace.comp and
// the ray-tracing pipeline's stages).
#define RFPT_BINDING_TLAS 0
#define RFPT_BINDING_ACCUM 1
#define RFPT_BINDING_COUNTERS 2
#define RFPT_BINDING_TEXTURES 3
#define RFPT_BINDING_GBUFFER 4              // radiance filtering: written by the trace pass (GBufferGeometry)
#define RFPT_BINDING_SAMPLES 5
#define RFPT_BINDING_DIRECT 6
#define RFPT_BINDING_AUX 7                  // first-hit albedo / normal / position sums (AOVs, denoisers, image filters)
#define RFPT_BINDING_DIRECT_ACCUM 8         // RFPT_FLAG_SPLIT_ACCUM: running sum of the direct part alone
#define RFPT_BINDING_STATS 9                // radiance filtering: per-pixel running moments (PixelStats)
#define RFPT_BINDING_GATHER 10              // radiance filtering: the compact record neighbours gather (GatherRecord)
#define RFPT_BINDING_GBUFFER_MATERIAL 11    // radiance filtering: the G-buffer's second half (GBufferMaterial)
#define RFPT_BINDING_TEXTURE_TRANSFORMS 12  // TextureTransform per texture slot (KHR_texture_transform)
#define RFPT_BINDING_LIGHT_INFO 13          // LightInfo: light selection and environment parameters
#define RFPT_BINDING_PUNCTUAL_LIGHTS 14     // PunctualLight[] (KHR_lights_punctual)
#define RFPT_BINDING_ENV_TEXELS 15          // environment, vec4 per texel (rows from +Y down): rgb radiance, w = probability of the texel
#define RFPT_BINDING_ENV_CDF 16             // environment sampling: marginal CDF over rows (H+1 floats), then per row a conditional CDF (W+1 floats)
#define RFPT_BINDING_TEMPORAL_AUX 17        // TemporalAuxPixel (temporal reuse)
#define RFPT_BINDING_DIRECT_GATHER 18       // radiance filtering with --rf-direct: the NEE record neighbours gather (DirectRecord)
#define RFPT_BINDING_SCENE_ADDRESSES 19     // SceneAddresses: where the vertex, index, geometry, material and emitter tables lie
#define RFPT_BINDING_CAMERA 20              // CameraParameters (a uniform buffer): the camera the frame's rays start from

// The ray-tracing-pipeline backend (path_trace.rgen): payload locations and miss-shader indices
// (their order in the shader binding table, engine/passes/path_trace_pass.cpp).
#define RFPT_PAYLOAD_HIT 0                  // HitRecord, filled by the closest-hit shader
#define RFPT_PAYLOAD_SHADOW 1               // uint: 1 when a shadow ray reached its end
#define RFPT_MISS_HIT 0                     // trace_miss.rmiss: clears the HitRecord
#define RFPT_MISS_SHADOW 1                  // trace_shadow.rmiss: marks the shadow ray unblocked

// Specialisation constant 0 of the trace and filter shaders: what the scene uses, so a scene
// pays in its shaders only for the features it has (RFPT_FEATURE_* bits; all on by default).
#define RFPT_SPEC_FEATURES 0
#define RFPT_FEATURE_EMISSIVE 1u           // emissive triangles
#define RFPT_FEATURE_PUNCTUAL 2u           // KHR_lights_punctual
#define RFPT_FEATURE_ENVIRONMENT 4u        // an environment light
#define RFPT_FEATURE_TRANSMISSION 8u       // KHR_materials_transmission
#define RFPT_FEATURE_VOLUME 16u            // KHR_materials_volume attenuation
#define RFPT_FEATURE_ALPHA 32u             // alphaMode MASK or BLEND
#define RFPT_FEATURE_TEXTURE_TRANSFORM 64u // KHR_texture_transform
#define RFPT_FEATURE_SPECULAR_TEXTURES 128u  // KHR_materials_specular textures
#define RFPT_FEATURE_GLOSSY 256u           // a material with a specular lobe (metallic, specular or transmission > 0)
#define RFPT_FEATURE_TEXTURES 512u         // a material with a texture (any slot)
#define RFPT_FEATURES_ALL 0xffffffffu

// PunctualLight::direction_type.w
#define RFPT_LIGHT_POINT 0u
#define RFPT_LIGHT_SPOT 1u
#define RFPT_LIGHT_DIRECTIONAL 2u

// Descriptor set 0 of the a-trous image filter (atrous.comp).
#define RFPT_ATROUS_BINDING_ACCUM 0
#define RFPT_ATROUS_BINDING_DIRECT_ACCUM 1
#define RFPT_ATROUS_BINDING_AUX 2
#define RFPT_ATROUS_BINDING_PING 3
#define RFPT_ATROUS_BINDING_PONG 4
#define RFPT_ATROUS_BINDING_OUTPUT 5

#define RFPT_ATROUS_PREPARE 0u
#define RFPT_ATROUS_STEP 1u
#define RFPT_ATROUS_COMPOSE 2u
// PREPARE: with fewer frames than this the per-pixel variance is unknown (1 frame) or unreliable,
// and SVGF estimates it spatially instead (7x7). Tiled renders need the wider apron until then
// (dependency_radius()).
#define RFPT_ATROUS_SPATIAL_VARIANCE_FRAMES 4u

// Descriptor set 0 of the radiance filtering pass (filter_indirect.comp).
#define RFPT_FILTER_BINDING_GBUFFER 0  // GBufferGeometry
#define RFPT_FILTER_BINDING_SAMPLES 1
#define RFPT_FILTER_BINDING_DIRECT 2
#define RFPT_FILTER_BINDING_STATS 3
#define RFPT_FILTER_BINDING_ACCUM 4
#define RFPT_FILTER_BINDING_COUNTERS 5
#define RFPT_FILTER_BINDING_AOV 6
#define RFPT_FILTER_BINDING_GATHER 7
#define RFPT_FILTER_BINDING_GBUFFER_MATERIAL 8
#define RFPT_FILTER_BINDING_RECORD_HISTORY 9   // GatherRecords of earlier frames, one image's worth per ring slot
#define RFPT_FILTER_BINDING_TEMPORAL 10        // TemporalConstants
#define RFPT_FILTER_BINDING_DIRECT_GATHER 11   // --rf-direct: DirectRecords of the image and its apron
#define RFPT_FILTER_BINDING_DIRECT_HISTORY 12  // --rf-direct under motion: earlier frames' DirectRecords, as RECORD_HISTORY

#define RFPT_NO_TEXTURE (-1)
#define RFPT_NO_EMITTER 0xffffffffu
// GeometryInfo::material's top bit: every vertex normal of the primitive is its triangle's face
// normal (flat shading, or a glTF primitive without normals), so a hit takes the geometric normal
// and reads none of the nine vertex-normal words (on lavapipe each is a per-lane gather).
#define RFPT_GEOMETRY_FLAT_NORMALS 0x80000000u
#define RFPT_GEOMETRY_MATERIAL_MASK 0x7fffffffu

// FrameConstants::flags
#define RFPT_FLAG_INJECT_NAN 1u    // tests: pixel 0 produces a NaN sample every frame
#define RFPT_FLAG_RF_SAMPLES 2u    // write G-buffer, direct light and radiance samples instead of accumulating
#define RFPT_FLAG_SPLIT_ACCUM 4u   // also accumulate the direct part alone (a-trous filters the rest)
#define RFPT_FLAG_TEMPORAL_AUX 16u        // also sum TemporalAuxPixel (temporal reuse)
#define RFPT_FLAG_INDEPENDENT_SAMPLES 8u  // tests: i.i.d. pixel jitter and light samples (no Sobol), for variance estimates
#define RFPT_FLAG_RF_DIRECT 32u           // with RF_SAMPLES: filtered pixels share their direct light too (DirectRecord, --rf-direct)

// GBufferTexel::specular.w
#define RFPT_GBUFFER_BACKGROUND 0u   // no surface: nothing to filter or gather
#define RFPT_GBUFFER_FILTER 1u       // filtered, and its sample is gathered by neighbours
#define RFPT_GBUFFER_PASSTHROUGH 2u  // emitter or near-specular: shaded unfiltered

// FilterConstants::mode
#define RFPT_RF_MODE_COPY 0u
#define RFPT_RF_MODE_MIS 1u
#define RFPT_TEMPORAL_MAX_RECORDS 8u   // frames of gather records radiance filtering may keep
#define RFPT_RF_MAX_TAPS 49u          // the pixels within RFPT_GATHER_APRON = 4 px
// The filter's tap loops truncate floats that stand for integers (squared pixel distances and their
// roots): GLSL's sqrt and pow need not be correctly rounded, and sqrt(16) just under 4 would drop
// a ring of taps. This much is added before truncating, and to the squared reach a tap's distance
// is compared with, so the ring on the boundary counts; distinct squared distances lie 1 apart.
// dependency_radius() (engine/render/tiled_render.cpp) repeats the loops' bounds and must add the same.
#define RFPT_RF_ROUNDING_GUARD 1e-3
// --rf-direct: only surfaces at least this rough share their direct light. A light sample's MIS
// weight suits the BSDF that drew it; a glossier receiver's peak can meet a light direction that
// weight did not damp, and one such record lit a whole kernel (a firefly blob on WaterBottle's
// metal cap). Smoother surfaces keep their NEE per pixel and gather no light records.
#define RFPT_RF_DIRECT_MIN_ROUGHNESS 0.5
#define RFPT_RF_FLAG_NO_SURFACE_TESTS 1u  // measurement only: drop the plane-distance and normal tests
#define RFPT_RF_FLAG_NO_BIAS_TEST 2u      // measurement only: drop the per-pixel kernel bias test
#define RFPT_RF_FLAG_TEMPORAL 4u          // the camera moved since the reset: per-pixel frame counts, history records
#define RFPT_RF_FLAG_DIRECT 8u            // --rf-direct: also filter the direct light (the DirectRecords)
// filter_indirect.comp's specialisation constant (RFPT_SPEC_FEATURES): the --rf-direct code is
// compiled in only for a renderer that uses it (it cost the default filter 30 % as a runtime branch).
#define RFPT_FILTER_SPEC_DIRECT 1u

// Temporal reuse under camera motion (engine/passes/reproject_pass.h): descriptor set 0 of the
// reprojection pass (reproject.comp), its push constant and TemporalConstants::flags.
#define RFPT_REPROJECT_BINDING_ACCUM 0          // this frame's buffers (rw): only this frame's sample so far
#define RFPT_REPROJECT_BINDING_AUX 1
#define RFPT_REPROJECT_BINDING_STATS 2
#define RFPT_REPROJECT_BINDING_DIRECT_ACCUM 3
#define RFPT_REPROJECT_BINDING_HISTORY_ACCUM 4  // the previous frame's (read)
#define RFPT_REPROJECT_BINDING_HISTORY_AUX 5
#define RFPT_REPROJECT_BINDING_HISTORY_STATS 6
#define RFPT_REPROJECT_BINDING_HISTORY_DIRECT_ACCUM 7
#define RFPT_REPROJECT_BINDING_TEMPORAL 8
#define RFPT_REPROJECT_BINDING_AUX_HISTORY 9    // the aux history each pixel takes, added in a second dispatch
#define RFPT_REPROJECT_BINDING_TEMPORAL_AUX 10
#define RFPT_REPROJECT_BINDING_HISTORY_TEMPORAL_AUX 11
#define RFPT_REPROJECT_BINDING_TEMPORAL_AUX_HISTORY 12  // as AUX_HISTORY
#define RFPT_REPROJECT_GATHER 0u   // push constant: reproject (reads this frame's aux of the neighbours)
#define RFPT_REPROJECT_MERGE 1u    // then add the aux history (the first dispatch must not change what neighbours read)
#define RFPT_REPROJECT_STATS 1u          // TemporalConstants::flags: reproject the RF moments
#define RFPT_REPROJECT_DIRECT_ACCUM 2u   // and the a-trous direct-light accumulation

#define RFPT_ALPHA_OPAQUE 0u
#define RFPT_ALPHA_MASK 1u
#define RFPT_ALPHA_BLEND 2u

// The device addresses (low, high 32 bits) of the tables every hit reads: common/scene.glsl reads
// them as buffer references. On lavapipe a storage-buffer load whose index differs across the 8
// SIMD lanes becomes a per-lane loop of bounds-checked scalar loads with branches, while a
// buffer-reference load is one masked vector gather; a hit reads about 50 such words (vertices,
// indices, geometry, material), so this is most of the shading cost per bounce (notes/measurements.md).
struct SceneAddresses {
  uvec4 vertices_indices;       // xy Vertex[], zw uint[] (the index buffer)
  uvec4 geometries_materials;   // xy GeometryInfo[], zw Material[]
  uvec4 emitters;               // xy EmissiveTriangle[], zw unused
  uvec4 unused;
};

// Interleaved vertex; position.xyz is also the BLAS build input (stride sizeof(Vertex)).
struct Vertex {
  vec4 position_u;  // xyz position (object space), w texcoord u
  vec4 normal_v;    // xyz normal (object space), w texcoord v
  vec4 tangent;     // xyz tangent, w bitangent sign; w == 0 means "derive from texcoords"
};

// One entry per (instance, primitive): instance custom index + geometry index selects it.
struct GeometryInfo {
  uint first_index;     // into the index buffer
  uint vertex_offset;   // added to every index
  uint material;        // the material's index, and RFPT_GEOMETRY_FLAT_NORMALS
  uint emitter_offset;  // first EmissiveTriangle of this instance's primitive, or RFPT_NO_EMITTER
};

struct Material {
  vec4 base_color;      // linear RGBA factor
  vec4 emission;        // rgb = emissiveFactor * emissive_strength
  vec4 specular;        // rgb = KHR_materials_specular specularColorFactor, w = specularFactor
  vec4 attenuation;     // KHR_materials_volume: rgb attenuationColor, w attenuationDistance (0: no attenuation)
  float metallic;
  float roughness;
  float normal_scale;
  float alpha_cutoff;
  int base_color_tex;
  int metallic_roughness_tex;
  int normal_tex;
  int emissive_tex;
  uint alpha_mode;
  uint double_sided;
  int specular_tex;        // KHR_materials_specular specularTexture (A channel)
  int specular_color_tex;  // KHR_materials_specular specularColorTexture (RGB, sRGB)
  float transmission;      // KHR_materials_transmission transmissionFactor
  float ior;               // KHR_materials_ior (1.5 when absent)
  float thickness;         // KHR_materials_volume thicknessFactor: 0 = thin-walled, > 0 = a closed volume
  int transmission_tex;    // KHR_materials_transmission transmissionTexture (R channel)
};

// KHR_texture_transform of one texture slot, applied in sample_texture:
// uv' = (dot(row0.xyz, (u, v, 1)), dot(row1.xyz, (u, v, 1))); identity when absent.
struct TextureTransform {
  vec4 row0;  // w = unused
  vec4 row1;
};

// A KHR_lights_punctual light in world space.
struct PunctualLight {
  vec4 position_range;   // xyz position (point, spot), w = range (0: infinite)
  vec4 direction_type;   // xyz unit direction the light points (spot, directional), w = RFPT_LIGHT_* (as float)
  vec4 intensity;        // rgb color * intensity: W/sr (point, spot) or W/m^2 (directional); w = selection pmf among punctual lights
  vec4 cone;             // x cos(outer), y cos(inner) (spot); z cumulative pmf up to and including this light; w unused
};

// Light selection over every kind of light (in proportion to estimated power) and the environment.
struct LightInfo {
  vec4 category_cdf;     // cumulative probability of choosing: x emissive triangles, y + punctual lights, z + environment (1)
  vec4 env_tint;         // rgb strength (times --env-color for a constant environment), w = 1 if camera rays see it
  vec4 env_rotation;     // x cos, y sin of the rotation about +Y; z, w unused
  uint env_width;
  uint env_height;
  uint punctual_count;
  uint emitter_count;
};

// A world-space emissive triangle for next-event estimation, chosen in proportion to its power.
struct EmissiveTriangle {
  vec4 p0;          // xyz, w = area
  vec4 p1;          // xyz, w = probability of choosing this triangle
  vec4 p2;          // xyz, w = cumulative probability up to and including this triangle
  vec4 uv01;        // texcoords of p0 (xy) and p1 (zw)
  vec4 uv2;         // texcoords of p2 (xy); z = material (as float bits), w = geometric-normal sign
};

// Per-pixel accumulation. sum/compensation are a Kahan pair so the mean stays accurate past 10^6
// samples; sum_sq feeds the per-pixel variance estimate. count is the number of valid samples.
struct AccumPixel {
  vec4 sum;        // rgb sum, w = valid sample count
  vec4 comp;       // Kahan compensation of sum
  vec4 sum_sq;     // rgb sum of squares
};

// The primary hit of this frame: what the filter needs to evaluate the pixel's own BSDF.
struct GBufferTexel {
  vec4 position;    // xyz world position, w = pixel footprint area at the hit (world units^2)
  vec4 normal;      // xyz geometric normal facing the camera, w = metallic
  vec4 shading;     // xyz shading normal (as the path tracer used it), w = roughness
  vec4 base_color;  // rgb base colour after texture lookup, w = specularFactor
  vec4 specular;    // rgb specularColorFactor, w = RFPT_GBUFFER_* kind (as float)
  vec4 wo;          // xyz outgoing direction (toward the camera), w = unused
};
// GBufferTexel is stored as two arrays of 48 bytes per pixel, the size of the accumulation
// buffer's texel: one storage buffer spans at most maxStorageBufferRange (128 MiB on lavapipe), so
// the G-buffer then limits the image size no more than the accumulation does.
struct GBufferGeometry {
  vec4 position;
  vec4 normal;
  vec4 shading;
};
struct GBufferMaterial {
  vec4 base_color;
  vec4 specular;
  vec4 wo;
};


// The first indirect bounce of this pixel's path: direction, pdf, and the radiance along it.
struct RadianceSample {
  vec4 direction_pdf;  // xyz direction w_j (world), w = pdf p_j(w_j); 0 when the path ended at the primary hit
  vec4 radiance;       // rgb L_j (float32: half floats overflow on bright paths), w = 1 if this frame's sample is finite
};

// Per-pixel running statistics for the adaptive kernel (luminance of the unfiltered estimates).
struct PixelStats {
  vec4 moments;  // x: sum of indirect Y, y: sum of Y^2, z: sum of direct, w: frames (only frames whose hit is filtered)
  // --rf-direct: the same of the primary hit's NEE estimate (x: sum of Y, y: sum of Y^2, z: 0, w:
  // frames), which it then filters with a kernel of its own (the direct light's sharper shadows
  // need a smaller one). Zero otherwise.
  vec4 direct_moments;
};

// Debug outputs of the filter (last frame): kernel radius in pixels, samples gathered, variance.
struct FilterAov {
  vec4 values;   // x: radius (pixels), y: gathered samples, z: variance estimate, w: world radius
};

struct FilterConstants {
  vec4 camera_position;  // xyz
  uint width;
  uint height;
  uint frame;            // frames accumulated before this one
  uint mode;             // RFPT_RF_MODE_*
  float threshold;       // relative standard error wanted of the accumulated pixel
  float max_window;      // window half-size cap in pixels
  float alpha;           // SPPM shrink exponent
  uint tap_radius2;      // tap budget as the largest squared pixel distance of a tap (whole rings)
  uint pad0;
  uint flags;            // RFPT_RF_FLAG_*
  uint pad1;
  uint pad2;
};

// A camera's pinhole frame (common/camera.glsl): right and up scaled by the half-angle tangents,
// so a pixel's direction is forward + ndc.x * right - ndc.y * up. Every camera type keeps one:
// projection and reprojection see a point from its position (a lens's centre).
struct ViewCamera {
  vec4 position;  // xyz; w unused
  vec4 right;
  vec4 up;
  vec4 forward;   // xyz; w: for a record ring slot, the weight of its records (0: none to read)
};

// CameraParameters::type
#define RFPT_CAMERA_PINHOLE 0u
#define RFPT_CAMERA_THIN_LENS 1u  // lens_radius > 0: depth of field, focused on the plane at focus_distance

// The camera of a frame (RFPT_BINDING_CAMERA), made on the host by engine/camera/camera_model.h.
// A pinhole has lens_radius 0 and shutter_open == shutter_close, and then draws neither a lens
// sample nor a time (common/sobol.glsl: the dimensions they are reserved); a thin lens reads the
// lens sample (the shutter fields are for motion blur to come).
struct CameraParameters {
  ViewCamera view;        // the pinhole frame (forward.w unused)
  uint type;              // RFPT_CAMERA_*
  uint film_width;        // the whole image in pixels: a tile's rays are aimed by their global pixel
  uint film_height;
  float lens_radius;      // the aperture's radius, world units
  float focus_distance;   // along forward, to the plane in focus
  float shutter_open;     // the shutter interval in frame time
  float shutter_close;
  uint pad0;
};

// Read by the reprojection pass and, under motion, the radiance filter. Host-written per frame.
struct TemporalConstants {
  ViewCamera current;
  ViewCamera previous;  // the camera of the frame the history buffers hold
  ViewCamera records[RFPT_TEMPORAL_MAX_RECORDS - 1];  // the camera each record ring slot was traced with
  uint width;
  uint height;
  uint record_stride;   // GatherRecords per ring slot (gather_record_count)
  uint flags;           // RFPT_REPROJECT_*
  float max_history;    // frames a reprojected accumulation may count
  uint history_r2;      // record taps: the pixels within this squared distance of the reprojected pixel
  uint pad0;
  uint pad1;
};

// Per-pixel sums of first-hit features over frames (background: zeros). Divide by the count in
// albedo.w: denoiser guides (OIDN), the a-trous edge stops and the --aov albedo,normal layers.
struct AuxPixel {
  vec4 albedo;    // rgb sum of the base colour, w = frames
  vec4 normal;    // xyz sum of the shading normal (world), w = frames that hit a surface
  vec4 position;  // xyz sum of the world position, w = sum of the camera distance
};

// Temporal reuse only (the trace pass writes it with RFPT_FLAG_TEMPORAL_AUX): what reprojection
// needs beyond AuxPixel to tell a light from the surface around it.
struct TemporalAuxPixel {
  vec4 emission;  // rgb sum of the first hit's emitted radiance, w = sum of its luminance squared
  // The last frame's first hit alone (overwritten, not summed), for reprojection under object
  // motion: its object-to-world transform (rows of the 3x4 matrix), its object-space position and
  // what it hit: its geometry-table index + 1 (0 on the background), unique per instance while
  // the TLAS stands, and its primitive's first index, which a TLAS rebuilt in another instance
  // order keeps (an instance that changed places then fails the match or the surface tests).
  vec4 object_to_world[3];
  vec4 object;  // xyz; w unused
  uvec4 key;    // xy; zw unused
};

struct AtrousConstants {
  uint width;
  uint height;
  uint mode;          // RFPT_ATROUS_*
  uint step;          // tap spacing of this iteration: 1, 2, 4, 8, 16
  float phi_color;    // luminance edge stop, in standard deviations (SVGF's sigma_l)
  float phi_normal;   // exponent of the normal edge stop (SVGF's sigma_n)
  float phi_depth;    // relative camera-distance edge stop
  uint src_is_ping;   // STEP: read ping, write pong (1) or the reverse (0); COMPOSE: which holds the result
};

struct Counters {
  uint dropped_samples;  // NaN/Inf samples dropped, never accumulated
  uint rays;             // rays traced (primary, bounce and shadow)
  uint pad0;
  uint pad1;
};

// The camera is not here but in CameraParameters (RFPT_BINDING_CAMERA), which has room for lens
// and shutter parameters that push constants would not.
struct FrameConstants {
  uint width;
  uint height;
  uint frame_index;      // samples already accumulated (0 on the first)
  uint seed;
  uint emitter_count;
  uint max_depth;
  uint rr_start_depth;
  uint flags;
  float rf_roughness_threshold;  // radiance filtering: rougher surfaces are filtered, smoother pass through
  // Tiled renders (engine/render/tiled_render.h): width x height above is this dispatch's tile, and
  // every per-pixel buffer is indexed within it; the tile's origin in the whole image and the whole
  // image's size give each pixel its global coordinate, from which its seeds, Sobol scrambles,
  // jitter, camera ray and footprint come, so a pixel is the same in every tiling (the camera's film
  // is the whole image too: CameraParameters::film_width, film_height). Untiled: origin
  // 0 and image size = width x height. The origin is packed x | y << 16 (sizes are at most 16384).
  uint tile_origin;
  uint image_width;
  uint image_height;
};

// The deform pass (shaders/deform.comp, engine/scene/deform_pass.*): poses the vertices of skinned
// and morphing meshes into the scene's vertex buffer, one dispatch per Scene::deformations entry.
#define RFPT_DEFORM_GROUP 64
#define RFPT_DEFORM_BINDING_REST 0        // the rest vertices of every deformation (Vertex)
#define RFPT_DEFORM_BINDING_POSED 1       // the scene's vertex buffer, written
#define RFPT_DEFORM_BINDING_INFLUENCES 2  // DeformInfluence
#define RFPT_DEFORM_BINDING_DELTAS 3      // vec4: per vertex and target, the POSITION, NORMAL, TANGENT deltas
#define RFPT_DEFORM_BINDING_WEIGHTS 4     // float: the morph weights of this pose
#define RFPT_DEFORM_BINDING_JOINTS 5      // mat4: the joint matrices of this pose
struct DeformInfluence {
  uvec4 joints;   // into the deformation's joint matrices
  vec4 weights;
};
struct DeformConstants {
  uint rest_first;       // first vertex in the rest buffer
  uint posed_first;      // first vertex in the scene's vertex buffer
  uint vertex_count;
  uint influence_sets;   // 0: no skin
  uint influence_first;  // into the influences
  uint target_count;
  uint delta_first;      // into the deltas
  uint weight_first;     // into the weights
  uint joint_first;      // into the joint matrices
  uint pad0, pad1, pad2;
};

// Test passes: run the path tracer's own shader code in isolation (tests/).
#define RFPT_TEST_BINDING_OUT 0
#define RFPT_TEST_BINDING_IN 1
struct BsdfTestConstants {
  vec4 wo;               // xyz outgoing direction in the local frame (z = normal)
  vec4 base_color;
  vec4 specular;         // rgb specularColor, w specularFactor
  float metallic;
  float roughness;
  uint sample_count;     // samples per invocation
  uint seed;
  uint mode;             // 0: sample, 1: eval+pdf at the input directions
  uint count;            // records to write
  float ior;             // KHR_materials_ior (0 = the opaque ior-1.5 make_bsdf)
  float transmission;
  uint flags;            // RFPT_BSDF_TEST_THIN, RFPT_BSDF_TEST_BACK_FACE
  uint pad0;
  uint pad1;
  uint pad2;
};
#define RFPT_BSDF_TEST_THIN 1u
#define RFPT_BSDF_TEST_BACK_FACE 2u
struct BsdfTestRecord {
  vec4 wi_pdf;           // sampled direction (xyz) and the pdf reported by sample()
  vec4 weight_pdf;       // rgb f*cos/pdf reported by sample(), w = pdf() evaluated at wi
  vec4 f_eval;           // rgb eval() at wi (with cosine), w = 1 if the sample is valid
};

// test_camera.comp: camera.glsl for one pixel and film sample (CameraTestCase), against the C++
// camera model.
struct CameraTestCase {
  vec4 pixel_film;       // xy global pixel (whole numbers), zw film sample in [0, 1)
  vec4 point;            // xyz a world point to project, w = a distance along the ray for the footprint
  vec4 lens_time;        // xy the lens sample in [0, 1)^2, z the time, w unused
};
struct CameraTestRecord {
  vec4 origin;           // xyz generate_ray's origin, w = pixel_footprint_area at distance point.w facing the ray
  vec4 direction;        // xyz generate_ray's direction
  vec4 projected;        // xy project_point(point), z = 1 if it lies in the image
  vec4 unprojected;      // xyz unproject_direction(pixel + film sample), unnormalised
};

struct AccumTestConstants {
  uint sample_count;     // values fed to the running mean per invocation
  uint seed;
  uint count;            // invocations
  uint pad0;
};

#ifdef __cplusplus
// common/scene.glsl reads these tables in 16-byte quads at these sizes (3, 1, 8 and 5 quads).
static_assert(sizeof(Vertex) == 48);
static_assert(sizeof(SceneAddresses) == 64);
static_assert(sizeof(GeometryInfo) == 16);
static_assert(sizeof(Material) == 128);
static_assert(sizeof(TextureTransform) == 32);
static_assert(sizeof(PunctualLight) == 64);
static_assert(sizeof(LightInfo) == 64);
static_assert(sizeof(EmissiveTriangle) == 80);
static_assert(sizeof(AccumPixel) == 48);
static_assert(sizeof(Counters) == 16);
static_assert(sizeof(GBufferTexel) == 96);
static_assert(sizeof(GBufferGeometry) == 48 && sizeof(GBufferMaterial) == 48);
static_assert(sizeof(RadianceSample) == 32);
static_assert(sizeof(PixelStats) == 32);
static_assert(sizeof(AuxPixel) == 48);
static_assert(sizeof(TemporalAuxPixel) == 96);
static_assert(sizeof(AtrousConstants) == 32);
static_assert(sizeof(FilterAov) == 16);
static_assert(sizeof(FilterConstants) == 64);
static_assert(sizeof(ViewCamera) == 64);
static_assert(sizeof(TemporalConstants) == 64 * (RFPT_TEMPORAL_MAX_RECORDS + 1) + 32);
static_assert(sizeof(CameraParameters) == 96);
static_assert(sizeof(CameraParameters) % 16 == 0, "std140 uniform block");
static_assert(sizeof(CameraParameters) <= 128, "test_camera.comp pushes it");
static_assert(sizeof(CameraTestCase) == 48 && sizeof(CameraTestRecord) == 64);
static_assert(sizeof(FrameConstants) == 48);
static_assert(sizeof(DeformInfluence) == 32 && sizeof(DeformConstants) == 48);
static_assert(sizeof(FrameConstants) <= 128, "push constant limit");
static_assert(sizeof(BsdfTestConstants) <= 128, "push constant limit");
static_assert(sizeof(BsdfTestRecord) == 48);
}  // namespace rfpt::gpu
#endif
#include "gather_record.h"
#endif
