// SPDX-License-Identifier: Apache-2.0
#include "paper_form.hpp"

#include <strainflow/arm.hpp>
#include <strainflow/channels.hpp>

#include <cstring>

namespace ch = sf::channels;

namespace sf {

namespace {
bool is3(const double v[3], double x, double y, double z) { return v[0] == x && v[1] == y && v[2] == z; }
bool same(const sf_material& a, const sf_material& b) {
  return a.youngs_modulus == b.youngs_modulus && a.shear_modulus == b.shear_modulus && a.poisson == b.poisson &&
         a.density == b.density;
}
}  // namespace

// The paper's arm (docs/model.md section 1): a yaw about +Y at the base's
// origin, a shoulder and an elbow about +Z, a fixed wrist turned about +Z
// only, the links of the shoulder and the elbow flexible with channels
// l2_* and l3_*, each as long as the distance to the next joint, the EECP
// on the end effector's +x. Fills `out` and returns "" when `r` has that
// shape; otherwise returns why not.
std::string paper_arm_of(const sf_robot& r, sf_paper_arm& out) {
  std::memset(&out, 0, sizeof out);
  out.struct_size = sizeof(sf_paper_arm);
  if (r.n_joints != 4) return "its chain has " + std::to_string(r.n_joints) + " joints, not 4";
  const sf_joint &yaw = *sf_robot_joint(&r, 0), &sh = *sf_robot_joint(&r, 1), &el = *sf_robot_joint(&r, 2),
                 &wr = *sf_robot_joint(&r, 3);
  static constexpr const char* kChannels[] = {"yaw", "shoulder", "elbow"};
  for (uint32_t k = 0; k < 3; ++k) {
    const sf_joint& j = *sf_robot_joint(&r, k);
    if (j.type != SF_JOINT_REVOLUTE) return std::string("joint '") + j.name + "' is not revolute";
    if (std::string(j.channel) != kChannels[k])
      return std::string("joint '") + j.name + "''s channel is '" + j.channel + "', not '" + kChannels[k] + "'";
    if (!is3(j.rpy, 0, 0, 0)) return std::string("joint '") + j.name + "' has an rpy";
  }
  if (!is3(yaw.axis, 0, 1, 0) || !is3(yaw.xyz, 0, 0, 0)) return "the yaw is not about +Y at the base's origin";
  if (!is3(sh.axis, 0, 0, 1) || !is3(el.axis, 0, 0, 1)) return "the shoulder and elbow do not both turn about +Z";
  if (!(el.xyz[0] > 0) || el.xyz[1] != 0 || el.xyz[2] != 0) return "the elbow is not on link 2's +x axis";
  if (wr.type != SF_JOINT_FIXED || !(wr.xyz[0] > 0) || wr.xyz[1] != 0 || wr.xyz[2] != 0 || wr.rpy[0] != 0 ||
      wr.rpy[1] != 0)
    return "the wrist is not a fixed joint on link 3's +x axis turned about +Z only";
  if (r.eecp_on_flexible >= 0 || r.eecp_offset[1] != 0 || r.eecp_offset[2] != 0 || r.eecp_offset[0] < 0)
    return "the EECP is not on the end effector's +x axis";
  if (r.n_flexible != 2 || sf_robot_flexible(&r, 0)->joint != 1 || sf_robot_flexible(&r, 1)->joint != 2)
    return "links 2 and 3 (the shoulder's and the elbow's) are not the flexible ones";
  const sf_flexible_link &f2 = *sf_robot_flexible(&r, 0), &f3 = *sf_robot_flexible(&r, 1);
  if (!beam_along_x(r, f2) || !beam_along_x(r, f3)) return "a flexible link's beam does not run along its +x";
  if (std::string(f2.prefix) != "l2" || std::string(f3.prefix) != "l3")
    return "the flexible links' channels are not l2_* and l3_*";
  if (f2.geometry.length != el.xyz[0] || f3.geometry.length != wr.xyz[0])
    return "a flexible link's length is not the distance to the next joint";
  if (!same(f2.material, r.material) || !same(f3.material, r.material)) return "a link has a material of its own";
  for (const sf_actuator* a : actuators(r)) {
    const std::string n = a->name;
    if (n == "ab" && a->joint == 1)
      out.act_ab = a->geometry;
    else if (n == "de" && a->joint == 2)
      out.act_de = a->geometry;
    else
      return "actuator '" + n + "' is not ab on the shoulder or de on the elbow";
  }
  std::memcpy(out.base, sh.xyz, sizeof out.base);
  out.link2 = f2.geometry;
  out.link3 = f3.geometry;
  out.ee_length = r.eecp_offset[0];
  out.ee_angle = wr.rpy[2];
  out.joint2_rigid = el.pinned ? 0 : 1;
  out.youngs_modulus = r.material.youngs_modulus;
  out.shear_modulus = r.material.shear_modulus;
  out.poisson = r.material.poisson;
  out.density = r.material.density;
  return "";
}

RobotModel model_of_paper_robot(const sf_paper_arm& r) {
  RobotModel m;
  m.name = "paper arm";
  m.base_link = "G";
  m.eecp_link = "end_effector";
  m.eecp_offset[0] = r.ee_length;
  m.material = {r.youngs_modulus, r.shear_modulus, r.poisson, r.density};
  m.chain.reserve(4);  // the pointers below stay valid
  auto joint = [&](const char* name, const char* parent, const char* child, JointType type) {
    RobotJoint j;
    j.name = name;
    j.parent = parent;
    j.child = child;
    j.type = type;
    j.channel = type == JointType::kFixed ? "" : name;
    m.chain.push_back(j);
    return &m.chain.back();
  };
  RobotJoint* yaw = joint("yaw", "G", "P", JointType::kRevolute);
  yaw->axis[0] = 0, yaw->axis[1] = 1;
  RobotJoint* sh = joint("shoulder", "P", "l2", JointType::kRevolute);
  sh->axis[0] = 0, sh->axis[2] = 1;
  std::memcpy(sh->xyz, r.base, sizeof r.base);
  RobotJoint* el = joint("elbow", "l2", "l3", JointType::kRevolute);
  el->axis[0] = 0, el->axis[2] = 1;
  el->xyz[0] = r.link2.length;
  RobotJoint* wr = joint("wrist", "l3", "end_effector", JointType::kFixed);
  wr->xyz[0] = r.link3.length;
  wr->rpy[2] = r.ee_angle;
  for (int l = 0; l < 2; ++l) {
    FlexibleLink f;
    const std::string name = l == 0 ? "l2" : "l3";
    f.link = name;
    f.prefix = name;
    f.joint = static_cast<size_t>(l) + 1;
    f.geometry = l == 0 ? r.link2 : r.link3;
    f.material = m.material;
    f.pinned = l == 0 && !r.joint2_rigid;
    f.kg_per_m = section_kg_per_m(f.geometry, f.material.density);
    m.flexible.push_back(f);
  }
  m.actuators.push_back({"ab", "shoulder", r.act_ab});
  m.actuators.push_back({"de", "elbow", r.act_de});
  m.up[0] = 0, m.up[1] = 1, m.up[2] = 0;  // G has y up
  return m;
}

std::string paper_form_notice(const std::string& file) {
  return "strainflow: " + file +
         " is the paper's arm in its own form, read through its adapter; "
         "pipeline_configs/robots/unlv_three_link_urdf.yaml (URDF "
         "and sidecar, docs/robots.md) describes the same arm and replaces it";
}

}  // namespace sf
