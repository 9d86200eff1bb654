// rfpt batch: one process renders frame after frame of one scene. The scene is loaded, and its
// acceleration structures built, once; each line on stdin is one frame's job and gets one JSON line
// on stdout. What a render farm's worker keeps running instead of paying the start-up per frame.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "apps/args.h"
#include "apps/command_guard.h"
#include "apps/commands.h"
#include "apps/host_memory_limit.h"
#include "apps/render_options.h"
#include "apps/render_request.h"
#include "camera/camera_path.h"
#include "render/job_output.h"
#include "render/render_job.h"
#include "scene/animation.h"
#include "scene/light_table.h"
#include "scene/scene.h"
#include "vk/context.h"

namespace rfpt {

const char* batch_usage() {
  static const std::string usage = std::string() +
      "usage: rfpt batch SCENE [RENDER_OPTIONS...] [--check]   (job lines on stdin)\n"
      "\n"
      "Loads SCENE with `rfpt render`'s options once, then renders one frame per line of standard input;\n"
      "the scene's acceleration structures and its device tables are built once and updated, not\n"
      "rebuilt, when --time poses an animated scene anew. Each line holds the options of one frame:\n"
      "\n"
      "  " + [] {
        std::string s;
        for (const std::string& n : batch_frame_options()) s += (s.empty() ? "--" : " --") + n;
        return s;
      }() + "\n"
      "\n"
      "with the meanings of `rfpt render --help` (--out is required; --path-frame needs --camera-path\n"
      "among the batch's options). A line's image is that of `rfpt render SCENE RENDER_OPTIONS LINE`,\n"
      "bit for bit, and its files are written atomically. Values may be quoted with \" or '; blank\n"
      "lines and lines starting with # are skipped.\n"
      "\n"
      "stdout: one JSON object per line. First {\"ready\": true, ...} once the scene is loaded and the\n"
      "device is open; then one per job line, in order:\n"
      "  {\"job\": N, \"ok\": true, \"out\": FILE, \"png\": FILE|null, \"stats\": FILE|null, \"seconds\": S,\n"
      "   \"spp\": N, \"width\": W, \"height\": H}\n"
      "  {\"job\": N, \"ok\": false, \"exit\": 2|3, \"error\": MESSAGE}\n"
      "A bad line (exit 2) is answered and the next line is read; a device failure (exit 3) is answered\n"
      "and ends the process with exit code 3. End of input ends it with 0.\n"
      "\n"
      "  --check              check each line (options, pose, camera, memory plan) and answer it\n"
      "                       without rendering or writing anything\n"
      "\n"
      "exit codes: 0 input ended, 2 bad SCENE or batch options (before the ready line), 3 device failure\n";
  return usage.c_str();
}

namespace {

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += char(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += char(c);
    }
  }
  return out + "\"";
}

std::string json_file(const std::string& path) { return path.empty() ? "null" : json_string(path); }

// Whitespace-separated words; '...' and "..." quote (a backslash escapes within "...").
std::vector<std::string> split_job_line(const std::string& line) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  for (size_t i = 0; i < line.size(); ++i) {
    char c = line[i];
    if (c == '\'' || c == '"') {
      const char quote = c;
      in_word = true;
      for (++i; i < line.size() && line[i] != quote; ++i) {
        if (quote == '"' && line[i] == '\\' && i + 1 < line.size()) ++i;
        word += line[i];
      }
      if (i >= line.size()) throw InputError(std::string("job line: unmatched ") + quote);
    } else if (c == ' ' || c == '\t' || c == '\r') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (in_word) words.push_back(word);
  return words;
}

Args parse_words(const std::vector<std::string>& words, const std::set<std::string>& values, const std::set<std::string>& flags) {
  std::vector<std::string> storage{"rfpt", "batch"};
  storage.insert(storage.end(), words.begin(), words.end());
  std::vector<char*> argv;
  for (std::string& w : storage) argv.push_back(w.data());
  return Args(int(argv.size()), argv.data(), 2, values, flags);
}

// How the session's scene is posed now: as loaded, or by an animation selection at a time.
struct Pose {
  bool posed = false;
  std::string animation;
  double time = 0.0;
  bool operator==(const Pose& o) const { return posed == o.posed && (!posed || (animation == o.animation && time == o.time)); }
};

int run(int argc, char** argv) {
  std::set<std::string> value_options, flags;
  add_render_options(&value_options, &flags);
  flags.insert("check");
  std::vector<std::string> base_words;
  for (int i = 2; i < argc; ++i) base_words.push_back(argv[i]);
  const Args base = parse_words(base_words, value_options, flags);
  if (base.flag("help")) {
    std::fputs(batch_usage(), stdout);
    return kExitOk;
  }
  const bool check = base.flag("check");
  CommonRules rules;
  rules.command = "batch";
  const CommonOptions common = parse_common_options(base, rules);
  const bool quiet = common.quiet;
  CameraPath path;
  const bool has_path = base.has("camera-path");
  if (has_path) path = load_camera_path(base.get("camera-path"));

  Scene scene = load_scene(common.scene_path, common.load);
  if (!quiet) std::fprintf(stderr, "rfpt: %s: lights: %s\n", common.scene_path.c_str(), describe_lights(scene).c_str());
  if (!quiet)
    for (auto& w : scene.warnings) std::fprintf(stderr, "rfpt: warning: %s\n", w.c_str());
  const bool animated = !scene.animations.empty();

  vk::ContextOptions co;
  co.validation = common.validate;
  co.device = common.device;
  co.backend = common.settings.backend;
  vk::Context ctx(co);
  SessionOptions so;
  so.scene_name = common.scene_path;
  so.host_memory = host_memory_limit_from_environment();
  RenderSession session(ctx, std::move(scene), so);
  Pose pose;  // as loaded

  std::printf("{\"ready\": true, \"scene\": %s, \"device\": %s, \"driver\": %s, \"check\": %s}\n", json_string(common.scene_path).c_str(),
              json_string(ctx.device_name()).c_str(), json_string(ctx.driver_name()).c_str(), check ? "true" : "false");
  std::fflush(stdout);

  std::string line;
  uint64_t job_index = 0;
  uint32_t validation_seen = 0;
  while (std::getline(std::cin, line)) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const uint64_t n = job_index++;
    auto answer_error = [&](int code, const std::string& message) {
      std::printf("{\"job\": %llu, \"ok\": false, \"exit\": %d, \"error\": %s}\n", (unsigned long long)n, code, json_string(message).c_str());
      std::fflush(stdout);
    };
    try {
      const std::vector<std::string> words = split_job_line(line);
      for (size_t i = 0; i < words.size(); ++i) {
        const std::string& w = words[i];
        if (w.rfind("--", 0) != 0) throw InputError("job line: unexpected '" + w + "' (a line holds only options and their values)");
        const size_t eq = w.find('=');
        const std::string name = w.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
        if (!batch_frame_options().count(name))
          throw InputError("job line: --" + name + " is not a per-frame option (give it to rfpt batch; see rfpt batch --help)");
        if (eq == std::string::npos) ++i;  // every per-frame option takes a value, which Args checks
      }
      std::vector<std::string> merged = base_words;
      merged.insert(merged.end(), words.begin(), words.end());
      // Later values win in Args: the line's options replace the batch's.
      const Args args = parse_words(merged, value_options, flags);
      RenderRequest request = parse_render_request(args, rules);
      const CommonOptions& c = request.common;
      // As `rfpt render` poses: the animations at --time (0 by default), at the shutter's middle
      // under a shutter (its frames pose a copy of their own).
      CommonOptions posing = c;
      if (request.shutter) posing.time = 0.5 * (request.shutter->open + request.shutter->close);
      Pose want;
      want.posed = true;
      want.animation = c.animation;
      want.time = posing.time;
      select_animation(session.scene(), c.animation);  // an animation the scene lacks is this line's error
      if (animated && !(want == pose)) {
        session.move_scene([&](Scene& s) { pose_scene(s, posing); });
        pose = want;
      }
      resolve_camera(request, session.scene(), has_path ? &path : nullptr);
      JobPlan plan = session.plan(request.job);
      if (check) {
        std::printf("{\"job\": %llu, \"ok\": true, \"check\": true, \"width\": %u, \"height\": %u}\n", (unsigned long long)n,
                    plan.tiles.region_width, plan.tiles.region_height);
        std::fflush(stdout);
        continue;
      }
      JobResult result = session.render(plan);
      write_image_files(result.image, request.files);
      if (!request.stats_path.empty()) write_stats_json(request.stats_path, session, request.job, result);
      if (ctx.validation_message_count() > validation_seen) {
        validation_seen = ctx.validation_message_count();
        answer_error(kExitDevice, "Vulkan validation message(s) while rendering " + request.files.exr);
        return kExitDevice;
      }
      std::printf("{\"job\": %llu, \"ok\": true, \"out\": %s, \"png\": %s, \"stats\": %s, \"seconds\": %.6f, \"spp\": %u, \"width\": %u, "
                  "\"height\": %u}\n",
                  (unsigned long long)n, json_string(request.files.exr).c_str(), json_file(request.files.png).c_str(),
                  json_file(request.stats_path).c_str(), result.wall_seconds, result.stats.frames, result.image.width, result.image.height);
      std::fflush(stdout);
    } catch (const InputError& e) {
      answer_error(kExitBadInput, e.what());
    } catch (const std::exception& e) {
      // The device or the driver: the process is not to be trusted with another frame.
      answer_error(kExitDevice, e.what());
      return kExitDevice;
    }
  }
  return kExitOk;
}

}  // namespace

int batch_command(int argc, char** argv) { return run_guarded([&] { return run(argc, argv); }); }

}  // namespace rfpt
