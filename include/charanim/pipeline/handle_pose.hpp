#pragma once
// Handle-driven key poses: key pose B is key pose A deformed by the user's handles through the
// same kernel fit as the animation (the handle posing that moving-least-squares tools offer).

#include <vector>

#include "charanim/core/anchors.hpp"
#include "charanim/correspond/keypose.hpp"
#include "charanim/io/handles.hpp"
#include "charanim/regression/erbf.hpp"

namespace charanim {

struct HandlePoses {
  KeyPoses poses;
  Anchors anchors;  // handles plus the character's samples moved by the handle field
};

// Fits a field to the handles, warps A by it to make B, and samples anchors A → B on the
// character (silhouette and an interior grid every `step` pixels) for the animation's fit.
HandlePoses make_handle_poses(const Image& image, const Matte& matte, const std::vector<Handle>& handles,
                              const ErbfOptions& fit, int step = 12);

}  // namespace charanim
