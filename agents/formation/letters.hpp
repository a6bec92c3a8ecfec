// The letters of the thesis's formation demo (fig. 4.8: 10 e-pucks drawing G, I, S, T) as
// point sets scaled into the arena. A plain library: no DDS, no clock, no randomness.
//
// Each letter is a few strokes (polylines) in letter units: height 2 (y from -1 to 1), width
// kLetterAspect * 2, centred on the origin. LetterPoints places n points at equal arc-length
// spacing along the strokes taken one after the other (the jump between two strokes carries
// no points), at the middle of each of the n equal parts of the total length, so no point
// sits on a stroke's end and two strokes meeting (the bar of a T) never give two points at
// one place. The letter is then scaled to a box in the arena (world mm, y up).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "idl/core/geometry.hpp"

namespace brids::formation {

enum class Letter { kG, kI, kS, kT };

// Width / height of every letter's box.
inline constexpr double kLetterAspect = 0.75;

// 'G' -> kG, ... (upper or lower case); nullopt for any other character.
std::optional<Letter> ParseLetter(char c);
char LetterChar(Letter letter);
// Parses "GIST" into letters; throws std::invalid_argument naming the first bad character.
std::vector<Letter> ParseLetters(std::string_view text);

using Stroke = std::vector<Vec2>;  // a polyline in letter units
std::vector<Stroke> LetterStrokes(Letter letter);

// Where a letter is drawn: its centre and height in world mm (width = kLetterAspect * height).
struct LetterBox {
  Vec2 center{1100, 900};
  double height_mm = 1200;
};

// The largest box of 'fraction' of the arena's height (or width / aspect, whichever is
// smaller) centred in an arena of width x height mm, kept 'margin_mm' from every wall.
// Throws std::invalid_argument when nothing fits.
LetterBox BoxInArena(double arena_width_mm, double arena_height_mm, double fraction,
                     double margin_mm);

// n points along 'letter' scaled into 'box' (world mm). n >= 1, else std::invalid_argument.
std::vector<Vec2> LetterPoints(Letter letter, std::size_t n, const LetterBox& box);

// The smallest distance between two points of 'points' (infinity for fewer than two).
double MinPairwiseDistance(const std::vector<Vec2>& points);

}  // namespace brids::formation
