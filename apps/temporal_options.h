#pragma once
// rfpt view's reuse across camera motion (RenderSettings::temporal): its options and its line of
// the heads-up display. `rfpt render` has a still camera and takes none of them.
#include <cstdio>
#include <set>
#include <string>

#include "apps/args.h"
#include "render/renderer.h"

namespace rfpt {

#define RFPT_TEMPORAL_OPTIONS_USAGE \
         "  --temporal on|off    on (default): a camera change keeps each pixel's history where reprojection\n" \
         "                       finds the same surface (rf with --temporal-records K > 1: also the last\n" \
         "                       frames' samples); off: a camera change restarts accumulation\n" \
         "  --temporal-records K rf: frames of samples the filter gathers, this one included (1..8, default 1)\n" \
         "  --temporal-decay D   rf: weight of a sample record per frame of its age (0..1, default 0.5)\n" \
         "  --temporal-history H frames a reprojected pixel's history may count (1..4096, default 8)\n"

inline void add_temporal_options(std::set<std::string>* value_options) {
  value_options->insert({"temporal", "temporal-records", "temporal-decay", "temporal-history"});
}

inline TemporalSettings parse_temporal_options(const Args& args) {
  TemporalSettings t;
  std::string on = args.get("temporal", "on");
  if (on != "on" && on != "off") throw InputError("--temporal must be on or off, got '" + on + "'");
  t.enabled = on == "on";
  if (!t.enabled && (args.has("temporal-records") || args.has("temporal-decay") || args.has("temporal-history")))
    throw InputError("--temporal-records, --temporal-decay and --temporal-history need --temporal on");
  t.record_frames = (uint32_t)args.count("temporal-records", t.record_frames, 1, RFPT_TEMPORAL_MAX_RECORDS);
  t.max_history = (uint32_t)args.count("temporal-history", t.max_history, 1, 4096);
  t.record_decay = (float)args.number("temporal-decay", t.record_decay);
  if (!(t.record_decay >= 0.0f && t.record_decay <= 1.0f))
    throw InputError("--temporal-decay must be in [0, 1], got '" + args.get("temporal-decay") + "'");
  return t;
}

// Record frames matter to radiance filtering only; the history bound to every method.
inline std::string temporal_hud_text(const TemporalSettings& t, Method method) {
  if (!t.enabled) return "temporal off";
  std::string s = "temporal: ";
  if (method == Method::RadianceFiltering) s += std::to_string(t.record_frames) + (t.record_frames == 1 ? " record frame, " : " record frames, ");
  return s + "history <=" + std::to_string(t.max_history);
}

}  // namespace rfpt
