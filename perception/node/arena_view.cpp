#include "perception/node/arena_view.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace brids::perception {

namespace {
const cv::Scalar kFloor(235, 235, 235);
const cv::Scalar kWall(60, 60, 60);
const cv::Scalar kGoal(40, 160, 40);
const cv::Scalar kInsect(20, 40, 90);
const cv::Scalar kTrail(60, 110, 200);
const cv::Scalar kText(20, 20, 20);

// 'label' then 'v' with 'decimals' decimals and 'unit'.
std::string Fmt(const std::string& label, double v, int decimals, const std::string& unit = "") {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*f", decimals, v);
  return label + buf.data() + unit;
}
}  // namespace

ArenaView::ArenaView(const config::World& world, double px_per_mm, int panel_px)
    : world_(world), scale_(px_per_mm), panel_(panel_px) {
  if (!(px_per_mm > 0.0) || !std::isfinite(px_per_mm)) {
    throw std::invalid_argument("viewer scale must be positive (px per mm), got " +
                                std::to_string(px_per_mm));
  }
  size_ = cv::Size(
      static_cast<int>(std::lround(world.arena().width_mm() * scale_)) + 2 * margin_ + panel_,
      static_cast<int>(std::lround(world.arena().height_mm() * scale_)) + 2 * margin_);
}

cv::Point ArenaView::ToPixel(const Vec2& w) const {
  return {margin_ + static_cast<int>(std::lround(w.x() * scale_)),
          margin_ + static_cast<int>(std::lround((world_.arena().height_mm() - w.y()) * scale_))};
}

cv::Vec3b ArenaView::RobotColour(std::int32_t id) {
  static const std::array<cv::Vec3b, 12> kColours{
      cv::Vec3b(200, 80, 30),  cv::Vec3b(30, 150, 230),  cv::Vec3b(160, 40, 160),
      cv::Vec3b(40, 180, 120), cv::Vec3b(40, 40, 210),   cv::Vec3b(180, 160, 20),
      cv::Vec3b(120, 90, 230), cv::Vec3b(20, 120, 60),   cv::Vec3b(230, 140, 200),
      cv::Vec3b(90, 60, 20),   cv::Vec3b(140, 220, 240), cv::Vec3b(100, 100, 100)};
  const auto n = static_cast<std::int32_t>(kColours.size());
  return kColours[static_cast<std::size_t>(((id - 1) % n + n) % n)];
}

cv::Mat ArenaView::Draw(const ViewState& s) const {
  cv::Mat img(size_, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto& arena = world_.arena();
  const cv::Point lo = ToPixel({0, arena.height_mm()});
  const cv::Point hi = ToPixel({arena.width_mm(), 0});
  cv::rectangle(img, lo, hi, kFloor, cv::FILLED);
  cv::rectangle(img, lo, hi, kWall, 2);
  // A 200 mm grid for scale.
  for (double x = 200; x < arena.width_mm(); x += 200) {
    cv::line(img, ToPixel({x, 0}), ToPixel({x, arena.height_mm()}), cv::Scalar(220, 220, 220), 1);
  }
  for (double y = 200; y < arena.height_mm(); y += 200) {
    cv::line(img, ToPixel({0, y}), ToPixel({arena.width_mm(), y}), cv::Scalar(220, 220, 220), 1);
  }
  const Vec2 goal(world_.goal().x_mm(), world_.goal().y_mm());
  const auto px = [&](double mm) {
    return std::max(1, static_cast<int>(std::lround(mm * scale_)));
  };
  cv::circle(img, ToPixel(goal), px(world_.goal().arrival_radius_mm()), kGoal, 2, cv::LINE_AA);
  cv::drawMarker(img, ToPixel(goal), kGoal, cv::MARKER_CROSS, px(60), 1);

  for (std::size_t i = 1; i < s.trail.size(); ++i) {
    cv::line(img, ToPixel(s.trail[i - 1]), ToPixel(s.trail[i]), kTrail, 1, cv::LINE_AA);
  }
  if (s.insect) {
    const double len = 45.0, wid = 22.0;  // the beetle, to scale
    const cv::Point c = ToPixel(s.insect->position);
    const double deg = -s.insect->theta * 180.0 / std::numbers::pi;
    cv::ellipse(img, c, cv::Size(px(len / 2), px(wid / 2)), deg, 0, 360, kInsect, cv::FILLED,
                cv::LINE_AA);
    cv::line(img, c, ToPixel(s.insect->position + UnitVector(s.insect->theta) * len * 0.8), kInsect,
             2, cv::LINE_AA);
  }
  const double body = world_.robot().body_radius_mm() > 0 ? world_.robot().body_radius_mm() : 35.0;
  for (const auto& [id, r] : s.robots) {
    const cv::Vec3b c = RobotColour(id);
    const cv::Scalar colour(c[0], c[1], c[2]);
    const cv::Point centre = ToPixel(r.pose.position);
    if (r.target) cv::line(img, centre, ToPixel(*r.target), colour, 1, cv::LINE_AA);
    cv::circle(img, centre, px(body), colour, cv::FILLED, cv::LINE_8);
    const Vec2 dir = UnitVector(r.pose.theta);
    cv::line(img, ToPixel(r.pose.position + dir * body * 0.55),
             ToPixel(r.pose.position + dir * body * 1.5), cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
    cv::putText(img, std::to_string(id), centre + cv::Point(px(body) + 2, -px(body)),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, kText, 1, cv::LINE_AA);
  }

  // Side panel.
  int y = 24;
  const int x = size_.width - panel_ + 8;
  auto text = [&](const std::string& t, double size = 0.45, const cv::Scalar& col = kText) {
    cv::putText(img, t, {x, y}, cv::FONT_HERSHEY_SIMPLEX, size, col, 1, cv::LINE_AA);
    y += static_cast<int>(40 * size);
  };
  text("BRIDS", 0.7);
  text("episode " + std::to_string(s.episode) + "  frame " + std::to_string(s.frame));
  if (!s.source.empty()) text("poses: " + s.source);
  if (s.insect) {
    text("insect-goal " + Fmt("", (s.insect->position - goal).norm(), 0, " mm"));
  }
  y += 6;
  for (const auto& [id, r] : s.robots) {
    const cv::Vec3b c = RobotColour(id);
    text("robot " + std::to_string(id) + Fmt("  q ", r.quality, 2), 0.45,
         cv::Scalar(c[0], c[1], c[2]));
    if (r.link) text("  " + *r.link, 0.4);
    const auto a = s.agents.find(id);
    if (a != s.agents.end()) {
      const ViewAgent& g = a->second;
      std::string line = " ";
      if (g.avg_reward) line += Fmt(" r ", *g.avg_reward, 3);
      if (g.score) line += Fmt(" s ", *g.score, 2);
      if (g.weight) line += Fmt(" w ", *g.weight, 2);
      text(line, 0.4);
    }
  }
  if (!s.last_record.empty()) {
    y += 6;
    text(s.last_record, 0.4);
  }
  return img;
}

}  // namespace brids::perception
