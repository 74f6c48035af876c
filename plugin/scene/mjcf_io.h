// Loading MJCF text into MuJoCo 2.2 and measuring the scene's loop-closure violation.
#pragma once

#include <mujoco/mujoco.h>

#include <string>

namespace rapr::scene {

/// Compiles MJCF text (no external assets) through MuJoCo's virtual file system.
/// @return the model (free with mj_deleteModel), or nullptr with `*error` = "<name>: <MuJoCo's message>".
mjModel* LoadMjcfString(const std::string& xml, const std::string& name, std::string* error);

/// Loads an MJCF file. @return nullptr with `*error` naming the file and MuJoCo's message on failure.
mjModel* LoadMjcfFile(const std::string& path, std::string* error);

/// Largest distance between the two anchors of any active `connect` equality, m, recomputed from
/// d->xpos / d->xmat (call after mj_kinematics, mj_forward or mj_step). noexcept, no allocation.
/// `which` (optional) receives the index of the worst equality (-1 when there is none).
double MaxConnectViolation_m(const mjModel* m, const mjData* d, int* which = nullptr) noexcept;

}  // namespace rapr::scene
