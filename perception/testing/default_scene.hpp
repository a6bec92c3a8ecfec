// Test helper: the default perception config (the conditions: 1024x768, 2.2 x 1.8 m
// arena, camera 2.5 m up, k1 = -0.05, 30 % vignetting, blur 1, noise 4, 70 mm markers at
// 50 mm) and its renderer, parsed through the real config loader.
#pragma once

#include <string>
#include <vector>

#include "idl/config/config_loader.hpp"
#include "perception/render/renderer.hpp"

namespace brids::perception::testing {

inline config::Config DefaultConfig(const std::vector<std::string>& overrides = {}) {
  return config::ParseConfig("", "<test defaults>", overrides).config;
}

inline Renderer DefaultRenderer(const config::Config& c) {
  return Renderer(c.perception().renderer(), c.perception().aruco(), c.world().arena().width_mm(),
                  c.world().arena().height_mm());
}

// The renderer's exact geometry without building a renderer.
inline ArenaGeometry DefaultGeometry(const config::Config& c) {
  return TrueGeometry(OverheadCamera(c.perception().renderer(), c.world().arena().width_mm(),
                                     c.world().arena().height_mm()),
                      c.perception().aruco().marker_height_mm());
}

}  // namespace brids::perception::testing
