#pragma once
// The viewer's animation clock: the time at which the scene's animations pose it. Interactive
// playback follows the wall clock; scripted runs (--frames) and the frame-step keys move by whole
// frames of 1/fps, so that a recording depends on its options alone. Once the clock has moved,
// time loops over [0, duration); before that it is the start time exactly (--time T, which may
// lie past the last key), so a viewer that has not played shows what `rfpt render --time T` does.
// No GLFW here: tests drive it directly.
#include <cstdint>
#include <string>

namespace rfpt {

class AnimationClock {
 public:
  // start: seconds (--time); duration: the longest of the playing animations (0: one pose for all
  // time, and time() stays at start); fps > 0: the frame of steps and of scripted playback.
  AnimationClock(double start, double duration, double fps, bool playing);

  bool playing() const { return playing_; }
  void set_playing(bool playing) { playing_ = playing; }
  void toggle() { playing_ = !playing_; }
  // The frame-step keys: stops playback and moves by `frames` frames (negative: back).
  void step(int frames);
  // A displayed frame of a scripted run, while playing: exactly 1/fps.
  void advance_frame();
  // Wall-clock seconds of interactive playback, while playing.
  void advance_seconds(double seconds);

  double time() const;
  double fps() const { return fps_; }
  double duration() const { return duration_; }

 private:
  double start_, duration_, fps_;
  bool playing_;
  int64_t steps_ = 0;    // whole frames moved: scripted frames and steps, exact
  double wall_ = 0.0;    // seconds moved by the wall clock, kept inside one loop
  bool moved_ = false;
};

// The HUD's phrase for it: "anim 0.375 / 2 s, playing, frame 1/8 s" (or stopped).
std::string playback_hud_text(const AnimationClock& clock);

}  // namespace rfpt
