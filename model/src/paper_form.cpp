// SPDX-License-Identifier: Apache-2.0
#include "paper_form.hpp"

#include <strainflow/channels.hpp>

#include <cstring>

namespace ch = sf::channels;

namespace sf {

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
  for (int l = 0; l < ch::kFlexLinks; ++l) {
    FlexibleLink f;
    const std::string name = ch::kLinkPrefix[l];
    f.link = name.substr(0, 2);  // "l2_" -> "l2"
    f.prefix = f.link;
    f.joint = static_cast<size_t>(l) + 1;
    f.geometry = l == 0 ? r.link2 : r.link3;
    f.material = m.material;
    f.pinned = l == 0 && !r.joint2_rigid;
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
