// Frame inputs through OpenCV, chosen by config: a V4L2 camera, a video file, or an image
// sequence (printf-style pattern; read file by file so one corrupt image is a counted bad
// frame, not the end of the stream).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <string>

#include "idl/config/perception.pb.h"

namespace brids::perception {

class SourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// kFailed: a live camera gave no frame in kLiveReadFailures reads in a row (unplugged, driver
// error): the source is gone, which is not the end of a stream.
enum class ReadStatus { kFrame, kCorrupt, kEnd, kFailed };

// Why the source could not give the last frame (after kCorrupt): 'cause' is a short label
// that groups rejected frames ("empty file", "not an image", "undecodable image", "unreadable
// file", "decoder error"), 'detail' names the file or the error for the log.
struct FrameProblem {
  std::string cause;
  std::string detail;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Reads the next frame into 'frame'. kCorrupt: this frame could not be decoded ('frame'
  // is empty) but the stream goes on; kEnd: no more frames (files); kFailed: the live camera
  // is gone (Problem() says why).
  virtual ReadStatus Read(cv::Mat& frame) = 0;
  [[nodiscard]] virtual std::string Describe() const = 0;
  // Why the last Read returned kCorrupt (unspecified after kFrame or kEnd).
  [[nodiscard]] const FrameProblem& Problem() const { return problem_; }
  // The frames a video file's container announces (-1: unknown, or not a file): fewer frames
  // read than announced are frames the decoder could not give.
  [[nodiscard]] virtual std::int64_t AnnouncedFrames() const { return -1; }

 protected:
  FrameProblem problem_;
};

// A live camera's reads (V4L2): a failed read is a bad frame (cause "camera read failed"), not
// the end of the stream, and the next read comes 'retry' later (a frame period: a failing
// device answers at once, and a failed read stands for one frame of the stream); after
// 'failure_limit' failed reads in a row (25 frame periods: 0.5 s at 50 fps), kFailed.
inline constexpr int kLiveReadFailures = 25;
std::unique_ptr<FrameSource> LiveCaptureSource(cv::VideoCapture capture, std::string name,
                                               std::chrono::nanoseconds retry,
                                               int failure_limit = kLiveReadFailures);

// Opens the source of 'config' ('path' already resolved by the caller). Throws SourceError
// naming the device or file when it cannot be opened; SIMULATED is fed by the renderer and
// cannot be opened here.
std::unique_ptr<FrameSource> OpenFrameSource(const config::CameraSource& config,
                                             const std::string& path);

}  // namespace brids::perception
