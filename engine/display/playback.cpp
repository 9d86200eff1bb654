#include "display/playback.h"

#include <cmath>
#include <cstdio>

namespace rfpt {

AnimationClock::AnimationClock(double start, double duration, double fps, bool playing)
    : start_(start), duration_(duration > 0.0 ? duration : 0.0), fps_(fps), playing_(playing) {}

void AnimationClock::step(int frames) {
  playing_ = false;
  steps_ += frames;
  moved_ = true;
}

void AnimationClock::advance_frame() {
  if (!playing_) return;
  ++steps_;
  moved_ = true;
}

void AnimationClock::advance_seconds(double seconds) {
  if (!playing_ || !(seconds > 0.0)) return;
  wall_ += seconds;
  // Hours of playback would otherwise lose the wall clock's precision against the steps.
  if (duration_ > 0.0) wall_ = std::fmod(wall_, duration_);
  moved_ = true;
}

double AnimationClock::time() const {
  // Duration 0: every key at 0 s, one pose for all time; the scene need not move (and restart).
  if (!moved_ || duration_ == 0.0) return start_;
  // The steps' part is computed from the integer count, so frame k of a scripted run is at
  // start + k / fps to the last bit, however long the run.
  double t = start_ + wall_ + double(steps_) / fps_;
  if (duration_ > 0.0) {
    t = std::fmod(t, duration_);
    if (t < 0.0) t += duration_;
  }
  return t;
}

std::string playback_hud_text(const AnimationClock& clock) {
  char b[128];
  std::snprintf(b, sizeof b, "anim %.3f / %.4g s, %s, frame 1/%.4g s", clock.time(), clock.duration(), clock.playing() ? "playing" : "stopped",
                clock.fps());
  return b;
}

}  // namespace rfpt
