// Pictures of episodes for people: the agent's view (the newest frame of its stack, scaled up)
// beside the environment's top view, with a caption; as PNG frames and/or an MP4. `priorlab env
// render` and the eval stage's videos (eval.videos) both draw with it.
#pragma once

#include <memory>
#include <string>

#include "priorlab/episode.h"

namespace priorlab {

struct FrameOptions {
  std::string png_dir;     // frame_NNNN.png here when not empty
  std::string video_file;  // an MP4 (mp4v) when not empty
  int every = 1;           // a picture every `every` steps (and the first and the last)
  std::string env_name;    // for the error when the task has no picture
};

// Whether the agent's view can be drawn: an HWC uint8 stack of RGB frames.
bool has_agent_view(const EnvSpec& spec);

class FrameWriter : public EpisodeObserver {
 public:
  FrameWriter(FrameOptions options, const EnvSpec& spec);
  ~FrameWriter() override;
  void on_begin(const Environment& env, const void* obs) override;
  void on_step(const Environment& env, const StepView& step) override;
  void on_end(const Environment& env, const EpisodeEnd& end) override;  // closes the video
  int written() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace priorlab
