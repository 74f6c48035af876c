// Loading MJCF text into MuJoCo 2.2 and measuring the scene's loop-closure violation.
#pragma once

#include <mujoco/mujoco.h>

#include <string>

namespace rapr::scene {

/// Compiles MJCF text (no external assets) through MuJoCo's virtual file system.
/// @return the model (free with mj_deleteModel), or nullptr with `*error` = "<name>: <MuJoCo's
/// message>".
mjModel* LoadMjcfString(const std::string& xml, const std::string& name, std::string* error);

/// Loads an MJCF file. @return nullptr with `*error` naming the file and MuJoCo's message on
/// failure.
mjModel* LoadMjcfFile(const std::string& path, std::string* error);

/// Largest distance between the two anchors of any active `connect` equality, m, recomputed from
/// d->xpos / d->xmat (call after mj_kinematics, mj_forward or mj_step). noexcept, no allocation.
/// `which` (optional) receives the index of the worst equality (-1 when there is none).
double MaxConnectViolation_m(const mjModel* m, const mjData* d, int* which = nullptr) noexcept;

/// MuJoCo 2.2's `mj_rnePostConstraint` restricted to the bodies on the path world -> `body`: writes
/// d->cacc of each of them, with the same operations in the same order (so the same numbers as a
/// full mj_rnePostConstraint for those bodies; the other bodies' cacc is left as it was). Reads
/// cdof, cdof_dot, qacc of the last mj_step / mj_forward and `qvel_step`: the qvel that step
/// started from (mj_step's integration has replaced d->qvel; copy it before mj_step), or nullptr
/// for d->qvel (after mj_forward). The full function walks all 21 bodies and all constraints
/// (~8 % of a step of the scene); the handle's chain has four (issue 13: the shipped scene has no
/// in-step F/T sensors, plugin/scene/README.md). noexcept, no allocation.
/// @return false when `body` is not a body of m (nothing written).
bool ChainAcceleration(const mjModel* m, mjData* d, int body,
                       const mjtNum* qvel_step = nullptr) noexcept;

/// What MuJoCo's `<force>` and `<torque>` sensors on `site` would read (site frame): the
/// interaction force between the site's body and its parent, from that body's cacc (call
/// ChainAcceleration on it first) and its external forces (xfrc_applied, contacts, connect / weld
/// forces on it), as mj_rnePostConstraint and mj_sensorAcc compute them. Only for a site on a
/// body without children (the handle): a parent's interaction force would need its subtree.
/// Writes d->cfrc_ext and d->cfrc_int of that body only. noexcept, no allocation.
/// @return false (ft zeroed) when `site` is out of range or its body has children.
bool LeafSiteForceTorque(const mjModel* m, mjData* d, int site, mjtNum force[3],
                         mjtNum torque[3]) noexcept;

}  // namespace rapr::scene
