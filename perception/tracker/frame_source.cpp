#include "perception/tracker/frame_source.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

namespace brids::perception {
namespace {

// A video file (failure_limit 0: a failed read is its end) or a live camera.
class CaptureSource : public FrameSource {
 public:
  CaptureSource(cv::VideoCapture capture, std::string name, int failure_limit,
                std::chrono::nanoseconds retry = {})
      : capture_(std::move(capture)),
        name_(std::move(name)),
        failure_limit_(failure_limit),
        retry_(retry) {}
  ReadStatus Read(cv::Mat& frame) override {
    try {
      if (capture_.read(frame) && !frame.empty()) {
        failures_ = 0;
        return ReadStatus::kFrame;
      }
    } catch (const cv::Exception& e) {
      frame.release();
      problem_ = {"decoder error", e.what()};
      return ReadStatus::kCorrupt;
    }
    if (failure_limit_ == 0) return ReadStatus::kEnd;
    frame.release();
    ++failures_;
    std::this_thread::sleep_for(retry_);  // a frame period (not a wait for something)
    const std::string n = std::to_string(failures_) + " failed read" + (failures_ > 1 ? "s" : "");
    if (failures_ >= failure_limit_) {
      problem_ = {"camera gone", name_ + ": no frame in " + n +
                                     " in a row (unplugged, or a "
                                     "driver error?)"};
      return ReadStatus::kFailed;
    }
    problem_ = {"camera read failed", name_ + ": no frame (" + n + " in a row)"};
    return ReadStatus::kCorrupt;
  }
  [[nodiscard]] std::string Describe() const override { return name_; }
  [[nodiscard]] std::int64_t AnnouncedFrames() const override {
    if (failure_limit_ != 0) return -1;
    const double n = capture_.get(cv::CAP_PROP_FRAME_COUNT);
    return n > 0 ? static_cast<std::int64_t>(std::llround(n)) : -1;
  }

 private:
  cv::VideoCapture capture_;
  std::string name_;
  int failure_limit_;
  std::chrono::nanoseconds retry_;
  int failures_ = 0;
};

class SequenceSource : public FrameSource {
 public:
  explicit SequenceSource(std::string pattern) : pattern_(std::move(pattern)) {}
  ReadStatus Read(cv::Mat& frame) override {
    const std::string file = Name(index_++);
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) return ReadStatus::kEnd;
    frame.release();
    const auto bytes = std::filesystem::file_size(file, ec);
    if (ec) {
      problem_ = {"unreadable file", file + ": " + ec.message()};
      return ReadStatus::kCorrupt;
    }
    if (bytes == 0) {
      problem_ = {"empty file", file + ": empty file (0 bytes)"};
      return ReadStatus::kCorrupt;
    }
    if (!std::ifstream(file, std::ios::binary)) {
      problem_ = {"unreadable file", file + ": cannot open for reading"};
      return ReadStatus::kCorrupt;
    }
    const std::string size = " (" + std::to_string(bytes) + " bytes)";
    try {
      if (!cv::haveImageReader(file)) {
        problem_ = {"not an image", file + ": not an image file OpenCV can read" + size};
        return ReadStatus::kCorrupt;
      }
      frame = cv::imread(file, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      frame.release();
    }
    if (frame.empty()) {
      problem_ = {"undecodable image", file +
                                           ": image data cannot be decoded (truncated or "
                                           "corrupt)" +
                                           size};
      return ReadStatus::kCorrupt;
    }
    return ReadStatus::kFrame;
  }
  [[nodiscard]] std::string Describe() const override { return "image sequence " + pattern_; }
  [[nodiscard]] std::string Name(int i) const {
    std::array<char, 4096> buf{};
    // The pattern comes from the configuration; it was checked to hold one integer field.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
    std::snprintf(buf.data(), buf.size(), pattern_.c_str(), i);
#pragma GCC diagnostic pop
    return buf.data();
  }

 private:
  std::string pattern_;
  int index_ = 0;
};

bool OneIntegerField(const std::string& pattern) {
  int fields = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < pattern.size() && (std::isdigit(static_cast<unsigned char>(pattern[j])) != 0)) ++j;
    if (j >= pattern.size() || pattern[j] != 'd') return false;
    ++fields;
    i = j;
  }
  return fields == 1;
}

}  // namespace

std::unique_ptr<FrameSource> LiveCaptureSource(cv::VideoCapture capture, std::string name,
                                               std::chrono::nanoseconds retry, int failure_limit) {
  return std::make_unique<CaptureSource>(std::move(capture), std::move(name),
                                         std::max(failure_limit, 1), retry);
}

std::unique_ptr<FrameSource> OpenFrameSource(const config::CameraSource& config,
                                             const std::string& path) {
  switch (config.kind()) {
    case config::CameraSource::V4L2: {
      const std::string name = "/dev/video" + std::to_string(config.device_index());
      const std::string field =
          " (perception.source.device_index " + std::to_string(config.device_index()) + ")";
      std::error_code ec;
      if (!std::filesystem::exists(name, ec)) {
        throw SourceError(name + ": no such V4L2 device" + field);
      }
      if (!std::filesystem::is_character_file(name, ec)) {
        throw SourceError(name + ": not a character device, so not a V4L2 camera" + field);
      }
      cv::VideoCapture cap;
      if (!cap.open(static_cast<int>(config.device_index()), cv::CAP_V4L2)) {
        throw SourceError(name +
                          ": cannot open as a V4L2 camera (busy, no permission, or not a "
                          "capture device)" +
                          field);
      }
      cap.set(cv::CAP_PROP_FRAME_WIDTH, config.width_px());
      cap.set(cv::CAP_PROP_FRAME_HEIGHT, config.height_px());
      cap.set(cv::CAP_PROP_FPS, config.fps());
      return LiveCaptureSource(
          std::move(cap), name,
          std::chrono::duration_cast<std::chrono::nanoseconds>(
              std::chrono::duration<double>(1.0 / std::max(config.fps(), 1.0))));
    }
    case config::CameraSource::VIDEO_FILE: {
      if (path.empty()) throw SourceError("perception.source.path: no video file configured");
      if (!std::filesystem::is_regular_file(path)) {
        throw SourceError(path + ": video file does not exist");
      }
      // FFmpeg's own log lines (a damaged packet, a frame without its reference) are not
      // printed raw: a frame it cannot decode is a missing frame, counted by the caller
      // (AnnouncedFrames). OPENCV_FFMPEG_LOGLEVEL set by the user wins.
      ::setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", 0);
      cv::VideoCapture cap;
      if (!cap.open(path, cv::CAP_FFMPEG)) throw SourceError(path + ": cannot open as a video");
      return std::make_unique<CaptureSource>(std::move(cap), path, 0);
    }
    case config::CameraSource::IMAGE_SEQUENCE: {
      if (!OneIntegerField(path)) {
        throw SourceError("perception.source.path: image-sequence pattern '" + path +
                          "' must hold exactly one %d field (e.g. frame_%05d.png)");
      }
      auto src = std::make_unique<SequenceSource>(path);
      if (!std::filesystem::exists(src->Name(0))) {
        throw SourceError(path + ": first image " + src->Name(0) + " does not exist");
      }
      return src;
    }
    case config::CameraSource::SIMULATED:
      break;
  }
  throw SourceError(
      "perception.source.kind: SIMULATED frames come from the renderer, not a device");
}

}  // namespace brids::perception
