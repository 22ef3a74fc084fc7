// SPDX-License-Identifier: Apache-2.0
// A flexible link's beam as the sidecar and the URDF give it (docs/robots.md,
// "The beam", "Masses"): its frame in its link's, its span and the rigid
// lever beyond it, and the masses that load the arm.
#pragma once

#include <string>

#include "core/src/value.hpp"
#include "robot_model.hpp"
#include "robot_urdf.hpp"

namespace sf {

// The beam frame of `f` (its axis, its faces) into f.beam, from the
// sidecar's `axis` and `face_y` at `path` of `v` or the rule; returns the
// span, the component of `tip` (the next joint's origin or the EECP, named
// `tip_name`) along the axis. Refuses a tip at or behind the link's origin
// along it where `length` is not given.
double beam_frame(const Source& src, const Value& v, const std::string& path, const double* tip,
                  const std::string& tip_name, FlexibleLink& f);
// The lever from the beam's tip (after its length is known) into f.lever;
// refused where it is longer than the beam.
void beam_lever(const Source& src, const Value& v, const std::string& path, const double* tip,
                const std::string& tip_name, FlexibleLink& f);
// What loads the beam (f.kg_per_m), and none of its link's mass as a point
// at `carrier`, the joint whose child it is.
void beam_mass(const UrdfTree& t, RobotJoint& carrier, FlexibleLink& f);
// Each chain joint's child link's URDF mass and centre of mass, and the
// masses of the links off the chain.
void chain_masses(const UrdfTree& t, RobotModel& m);

}  // namespace sf
