#pragma once
// A rendering method (pt, rf, ...) in one place: what it is called and which options it takes
// (MethodInfo, the registry entry), what it needs of the trace pass and of the device, how far its
// result reads neighbouring pixels (the tiler's apron), and the passes it records after the trace
// pass and the image it resolves (RenderMethod, one per Renderer). The Renderer drives whichever
// method is active through this interface and knows none of them; adding a method is a file of its
// own and a line in methods.cpp.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "passes/trace_outputs.h"
#include "scene/scene.h"
#include "shaders/shared.h"
#include "vk/timer.h"

namespace rfpt {

enum class Method : uint32_t;
struct RenderSettings;
struct RenderStats;
struct FrameImage;

// One option of a method, declared once: the command line, --help and the benches all read it
// from here. apply() parses the value into the settings and throws InputError naming the option.
struct MethodOption {
  const char* name;   // without the dashes: "rf-threshold"
  const char* value;  // the value's placeholder in --help ("T"), or nullptr for a flag
  const char* help;   // --help text; continuation lines start with their indentation
  std::function<void(const std::string& value, RenderSettings& settings)> apply;
};

// What a method's passes read and write besides the trace outputs.
struct MethodSetup {
  const vk::Context& ctx;
  const RenderSettings& settings;     // width x height: the largest tile the Renderer renders
  const TraceOutputs& trace;
  const vk::Buffer& temporal_constants;  // gpu::TemporalConstants, written by the Renderer per frame under temporal reuse
};

// One frame as the method's passes see it.
struct MethodFrame {
  const gpu::FrameConstants& constants;  // frame_index: the frames accumulated before this one
  const Camera& camera;                  // what the frame is traced from
  uint32_t width, height;                // the dispatch (this tile)
  bool temporal_active;                  // the camera moved since the reset, with temporal reuse on
  uint32_t frames_since_move;            // including none of this frame
  vk::GpuTimer& timer;
  VkPipelineStageFlags shader_stages;    // the trace pass's and the compute passes', for barriers
};

class RenderMethod {
 public:
  virtual ~RenderMethod() = default;
  // Per frame, after the trace pass (and the reprojection) have written the trace outputs.
  virtual void record_frame(VkCommandBuffer /*cmd*/, const MethodFrame& /*frame*/) {}
  // After a submitted batch of frames first..first+count-1 traced with `camera`.
  virtual void frames_done(uint32_t /*first*/, uint32_t /*count*/, const Camera& /*camera*/) {}
  // Accumulation restarts.
  virtual void reset() {}
  // Under temporal reuse the method's share of the frame's gpu::TemporalConstants (the Renderer
  // fills the cameras and sizes).
  virtual void write_temporal_constants(gpu::TemporalConstants& /*tc*/, uint32_t /*frames*/, bool /*temporal_active*/) const {}
  // An image filter that runs on the accumulation when asked rather than per frame: before
  // resolve(), and for each frame the viewer displays. The accumulation holds a width x height
  // tile of `frames` frames.
  virtual void run_image_filter(uint32_t /*width*/, uint32_t /*height*/, uint32_t /*frames*/, RenderStats& /*stats*/) {}
  // Adds the method's part to the image the Renderer resolved from the accumulation (its own mean
  // where it filters the image, its AOVs).
  virtual void resolve(FrameImage& /*image*/) const {}
  // What the viewer shows instead of the accumulation (vec4 per pixel), or null.
  virtual const vk::Buffer* display_image() const { return nullptr; }
  // The method's gpu::FilterAov per pixel (the viewer's radius and variance views), or null.
  virtual const vk::Buffer* display_aov() const { return nullptr; }
};

struct MethodInfo {
  Method id;
  const char* name;     // --method word
  const char* label;    // the viewer's HUD and title
  const char* summary;  // --help: what it is, one line or two
  std::vector<MethodOption> options;
  // RFPT_FLAG_* of the trace pass: which trace outputs it writes for the method.
  std::function<uint32_t(const RenderSettings&)> trace_flags;
  // The method's own device buffers for a width x height render (the trace outputs are declared
  // by TraceOutputs::declare), in the order their limits are checked.
  std::function<void(const RenderSettings&, uint32_t width, uint32_t height, std::vector<BufferNeed>*)> buffers;
  // How many pixels away a pixel's final value may read another pixel's data (the tiler's apron);
  // frames: the spp to be rendered, 0 if not known yet (a time budget).
  std::function<uint32_t(const RenderSettings&, uint32_t frames)> dependency_radius;
  // Empty if these settings are valid for the method, else why not (one line).
  std::function<std::string(const RenderSettings&)> check;
  std::function<std::unique_ptr<RenderMethod>(const MethodSetup&)> create;
};

// The registry, in the order the viewer's number keys take them.
const std::vector<const MethodInfo*>& all_methods();
const MethodInfo& method_info(Method id);
const MethodInfo& method_info(const RenderSettings& settings);  // of settings.method
const MethodInfo* find_method(const std::string& name);         // by --method word, or null
std::string method_names(const char* separator);                // "pt|rf|..." with "|"
std::string method_choices();                                   // "pt, rf or ...", for messages

// The --help lines of every method's options.
std::string method_options_usage();
// One --help entry: `head` ("  --name VALUE"), then `text` from the description column, its
// continuation lines indented to it.
std::string help_entry(const std::string& head, const std::string& text);

// Applies the options the command line gave: `value(name)` is the option's value if given (""
// for a flag), else nullopt. With methods_must_match, an option of a method other than
// settings.method is an error (it would do nothing); the viewer, which switches methods at run
// time, keeps them for then. Throws InputError naming the option.
void apply_method_options(const std::function<std::optional<std::string>(const char* name)>& value, RenderSettings& settings,
                          bool methods_must_match);
// Every option name, and which of them are flags (for the argument parser).
void method_option_names(std::vector<std::string>* values, std::vector<std::string>* flags);

}  // namespace rfpt
