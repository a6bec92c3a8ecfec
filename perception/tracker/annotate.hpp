// The tracker's annotated view of a camera frame (the live window and headless snapshots of
// brids_tracker): every tracked robot's marker square, id and heading, the beetle's body axis
// with its head, and the entities that are LOST, drawn over the frame at camera resolution.
// A plain function (no window, no files): the caller shows or writes the image.
#pragma once

#include <opencv2/core.hpp>

#include "perception/camera/camera_model.hpp"
#include "perception/tracker/tracker.hpp"

namespace brids::perception {

// Annotation colours (BGR). Each entity's centre is marked by a filled dot of 'kDotRadiusPx'
// in its colour, drawn last so that nothing covers it.
inline const cv::Vec3b kMeasuredColour{0, 255, 0};     // robot measured this frame
inline const cv::Vec3b kPredictedColour{0, 200, 255};  // robot bridged by the motion filter
inline const cv::Vec3b kBeetleColour{255, 0, 255};     // the insect, axis and head
inline const cv::Vec3b kLostColour{0, 0, 255};         // the "LOST" list, a rejected frame
inline constexpr int kDotRadiusPx = 3;

// The annotated BGR copy of 'frame' (grey or BGR; an empty or unusable frame gives a black
// image of 'geometry''s size, labelled with the rejection). Robots are drawn on the marker
// plane at 'marker_size_mm', the beetle on the floor with a 'beetle_length_mm' axis.
cv::Mat Annotate(const cv::Mat& frame, const FrameResult& result, const ArenaGeometry& geometry,
                 double marker_size_mm, double beetle_length_mm);

}  // namespace brids::perception
