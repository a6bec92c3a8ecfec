#include "agents/formation/letters.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace brids::formation {

namespace {

constexpr double kHalfWidth = kLetterAspect;  // letter units: height 2, width 2 * aspect
constexpr int kArcSegments = 96;

// An elliptic arc around 'center' with radii (rx, ry) from angle 'from' to 'to' (degrees,
// CCW; to < from runs clockwise).
Stroke Arc(Vec2 center, double rx, double ry, double from_deg, double to_deg) {
  Stroke s;
  for (int k = 0; k <= kArcSegments; ++k) {
    const double t = (from_deg + (to_deg - from_deg) * k / kArcSegments) * std::numbers::pi / 180;
    s.emplace_back(center.x() + rx * std::cos(t), center.y() + ry * std::sin(t));
  }
  return s;
}

double Length(const Stroke& s) {
  double l = 0;
  for (std::size_t k = 1; k < s.size(); ++k) l += (s[k] - s[k - 1]).norm();
  return l;
}

// The point at arc length 'at' along 's' (clamped to its ends).
Vec2 PointAt(const Stroke& s, double at) {
  for (std::size_t k = 1; k < s.size(); ++k) {
    const double seg = (s[k] - s[k - 1]).norm();
    if (at <= seg && seg > 0) return s[k - 1] + (s[k] - s[k - 1]) * (at / seg);
    at -= seg;
  }
  return s.back();
}

}  // namespace

std::optional<Letter> ParseLetter(char c) {
  switch (std::toupper(static_cast<unsigned char>(c))) {
    case 'G':
      return Letter::kG;
    case 'I':
      return Letter::kI;
    case 'S':
      return Letter::kS;
    case 'T':
      return Letter::kT;
    default:
      return std::nullopt;
  }
}

char LetterChar(Letter letter) {
  switch (letter) {
    case Letter::kG:
      return 'G';
    case Letter::kI:
      return 'I';
    case Letter::kS:
      return 'S';
    case Letter::kT:
      return 'T';
  }
  return '?';
}

std::vector<Letter> ParseLetters(std::string_view text) {
  if (text.empty()) throw std::invalid_argument("no letters given (choose from G, I, S, T)");
  std::vector<Letter> out;
  for (char c : text) {
    const auto l = ParseLetter(c);
    if (!l) {
      throw std::invalid_argument("letter '" + std::string(1, c) + "' in \"" + std::string(text) +
                                  "\" is not one of G, I, S, T");
    }
    out.push_back(*l);
  }
  return out;
}

std::vector<Stroke> LetterStrokes(Letter letter) {
  const double w = kHalfWidth;
  switch (letter) {
    case Letter::kG: {
      // An open ring from the upper right round to the middle of the right side, then the
      // bar inward.
      Stroke ring = Arc({0, 0}, w, 1, 45, 360);
      ring.emplace_back(0.15 * w, 0);
      return {ring};
    }
    case Letter::kI:
      // Top bar, stem (short of the bars), bottom bar.
      return {
          {{-0.6 * w, 1}, {0.6 * w, 1}}, {{0, 0.6}, {0, -0.6}}, {{-0.6 * w, -1}, {0.6 * w, -1}}};
    case Letter::kS: {
      Stroke upper = Arc({0, 0.5}, w, 0.5, 30, 270);
      Stroke lower = Arc({0, -0.5}, w, 0.5, 90, -150);
      upper.insert(upper.end(), lower.begin() + 1, lower.end());
      return {upper};
    }
    case Letter::kT:
      return {{{-w, 1}, {w, 1}}, {{0, 0.75}, {0, -1}}};
  }
  return {};
}

LetterBox BoxInArena(double arena_width_mm, double arena_height_mm, double fraction,
                     double margin_mm) {
  const double height = std::min({fraction * arena_height_mm, arena_height_mm - 2 * margin_mm,
                                  (arena_width_mm - 2 * margin_mm) / kLetterAspect});
  if (!(height > 0) || !(fraction > 0)) {
    throw std::invalid_argument("no letter fits in a " + std::to_string(arena_width_mm) + " x " +
                                std::to_string(arena_height_mm) + " mm arena with a margin of " +
                                std::to_string(margin_mm) + " mm");
  }
  return {Vec2(arena_width_mm / 2, arena_height_mm / 2), height};
}

std::vector<Vec2> LetterPoints(Letter letter, std::size_t n, const LetterBox& box) {
  if (n == 0) throw std::invalid_argument("a letter needs at least one point");
  const std::vector<Stroke> strokes = LetterStrokes(letter);
  double total = 0;
  for (const auto& s : strokes) total += Length(s);
  const double spacing = total / static_cast<double>(n);
  const double scale = box.height_mm / 2;
  std::vector<Vec2> out;
  out.reserve(n);
  std::size_t stroke = 0;
  double before = 0;  // length of the strokes before 'stroke'
  for (std::size_t k = 0; k < n; ++k) {
    const double at = (static_cast<double>(k) + 0.5) * spacing;
    while (stroke + 1 < strokes.size() && at > before + Length(strokes[stroke])) {
      before += Length(strokes[stroke]);
      ++stroke;
    }
    out.push_back(box.center + scale * PointAt(strokes[stroke], at - before));
  }
  return out;
}

double MinPairwiseDistance(const std::vector<Vec2>& points) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      best = std::min(best, (points[i] - points[j]).norm());
    }
  }
  return best;
}

}  // namespace brids::formation
