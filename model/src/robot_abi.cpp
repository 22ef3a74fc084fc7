// SPDX-License-Identifier: Apache-2.0
#include "robot_abi.hpp"

#include <strainflow/arm.hpp>

#include "paper_form.hpp"
#include "robot.hpp"

#include <algorithm>
#include <cstddef>
#include <cstring>

namespace sf {
namespace {

// ABI 2.2's fields took reserved slots: sf_robot's size is 2.0's.
static_assert(offsetof(sf_robot, reserved) + sizeof(void*) * 3 == sizeof(sf_robot));
static_assert(offsetof(sf_robot, up) + sizeof(void*) * 8 == sizeof(sf_robot));

sf_material material_of(const Material& m) { return {m.youngs_modulus, m.shear_modulus, m.poisson, m.density}; }

int flexible_child_of(const RobotModel& m, size_t joint) {
  for (size_t f = 0; f < m.flexible.size(); ++f)
    if (m.flexible[f].joint == joint) return static_cast<int>(f);
  return -1;
}

}  // namespace

RobotAbi::RobotAbi(RobotModel model, std::string file) : model_(std::move(model)), file_(std::move(file)) {
  const RobotModel& m = model_;
  layout_ = scan_layout(m);
  for (const auto& c : layout_) layout_ptrs_.push_back(c.c_str());
  for (size_t k = 0; k < m.chain.size(); ++k) {
    const RobotJoint& j = m.chain[k];
    sf_joint s{};
    s.name = j.name.c_str();
    s.parent = j.parent.c_str();
    s.child = j.child.c_str();
    s.type = j.type == JointType::kRevolute    ? SF_JOINT_REVOLUTE
             : j.type == JointType::kPrismatic ? SF_JOINT_PRISMATIC
                                               : SF_JOINT_FIXED;
    std::copy(j.xyz, j.xyz + 3, s.xyz);
    std::copy(j.rpy, j.rpy + 3, s.rpy);
    std::copy(j.axis, j.axis + 3, s.axis);
    s.channel = j.channel.c_str();
    s.on_flexible = k > 0 ? flexible_child_of(m, k - 1) : -1;
    s.pinned = s.on_flexible >= 0 && m.flexible[static_cast<size_t>(s.on_flexible)].pinned ? 1 : 0;
    s.limited = j.limited ? 1 : 0;
    s.lower = j.lower;
    s.upper = j.upper;
    s.child_mass = j.child_mass;
    std::copy(j.child_com, j.child_com + 3, s.child_com);
    s.mimic = -1;
    for (size_t i = 0; i < m.chain.size() && !j.mimic.empty(); ++i)
      if (m.chain[i].name == j.mimic) s.mimic = static_cast<int32_t>(i);
    s.mimic_multiplier = j.mimic_multiplier;
    s.mimic_offset = j.mimic_offset;
    joints_.push_back(s);
  }
  for (const auto& f : m.flexible) {
    sf_flexible_link s{};
    s.link = f.link.c_str();
    s.prefix = f.prefix.c_str();
    s.joint = static_cast<uint32_t>(f.joint);
    s.geometry = f.geometry;
    s.material = material_of(f.material);
    std::copy(f.beam, f.beam + 9, s.beam);
    s.kg_per_m = f.kg_per_m;
    flexible_.push_back(s);
  }
  for (const auto& a : m.actuators) {
    uint32_t j = 0;
    while (j < m.chain.size() && m.chain[j].name != a.joint) ++j;
    actuators_.push_back({a.name.c_str(), j, a.geometry});
  }
  robot_.struct_size = sizeof(sf_robot);
  robot_.name = m.name.c_str();
  robot_.base_link = m.base_link.c_str();
  robot_.eecp_link = m.eecp_link.c_str();
  std::copy(m.eecp_offset, m.eecp_offset + 3, robot_.eecp_offset);
  robot_.eecp_on_flexible = m.chain.empty() ? -1 : flexible_child_of(m, m.chain.size() - 1);
  robot_.material = material_of(m.material);
  robot_.n_joints = static_cast<uint32_t>(joints_.size());
  robot_.joint_stride = sizeof(sf_joint);
  robot_.joints = joints_.data();
  robot_.n_flexible = static_cast<uint32_t>(flexible_.size());
  robot_.flexible_stride = sizeof(sf_flexible_link);
  robot_.flexible = flexible_.data();
  robot_.n_actuators = static_cast<uint32_t>(actuators_.size());
  robot_.actuator_stride = sizeof(sf_actuator);
  robot_.actuators = actuators_.data();
  robot_.n_channels = static_cast<uint32_t>(layout_ptrs_.size());
  robot_.channels = layout_ptrs_.data();
  std::copy(m.up, m.up + 3, robot_.up);
  robot_.world_frame = m.world_frame.c_str();
  robot_.eecp_frame = m.eecp_frame.c_str();
  why_not_paper_ = paper_arm_of(robot_, paper_);
  // What plugins of ABI 2.0-2.2 cannot take (for_abi).
  for (const sf_flexible_link* f : sf::flexible_links(robot_))
    if (not_x_.empty() && !sf::beam_along_x(robot_, *f)) not_x_ = f->link;
  for (const sf_joint* j : sf::joints(robot_))
    if (mimic_.empty() && sf::mimics(robot_, *j)) mimic_ = j->name;
}

std::string RobotAbi::maker_of(const std::string& c) const {
  for (const ChannelRole& r : channel_roles(model_))
    if (r.name == c) return r.maker;
  return "";
}

const sf_robot* RobotAbi::for_abi(uint32_t abi_major, uint32_t abi_minor, std::string& refusal) const {
  // Before 2.3 every beam ran along its link's +x: such a plugin would
  // read this one's gages and tips in the wrong frame.
  if (abi_major == SF_ABI_MAJOR && abi_minor < 3 && !not_x_.empty()) {
    refusal = file_ + ": flexible link '" + not_x_ +
              "' is a beam along another axis of its frame than +x, which plugins of ABI 2.0-2.2 take every beam "
              "to run along";
    return nullptr;
  }
  // ... and a channel for every moving joint.
  if (abi_major == SF_ABI_MAJOR && abi_minor < 3 && !mimic_.empty()) {
    refusal = file_ + ": joint '" + mimic_ +
              "' takes its value from another (a URDF mimic) and has no channel, which plugins of ABI 2.0-2.2 "
              "expect every moving joint to have";
    return nullptr;
  }
  if (abi_major == SF_ABI_MAJOR) return &robot_;
  if (abi_major == 1 && paper()) return reinterpret_cast<const sf_robot*>(&paper_);
  refusal = abi_major == 1 ? abi1_refusal(file_, why_not_paper_) : "ABI " + std::to_string(abi_major) + ".x is unknown";
  return nullptr;
}

}  // namespace sf
