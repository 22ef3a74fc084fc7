/* SPDX-License-Identifier: Apache-2.0 */
/* The robot as plugins of ABI 2.x receive it (docs/robots.md): part of the
 * plugin ABI (<strainflow/abi.h>, whose version covers it), defined by the
 * domain floor (model/) because the engine itself knows nothing of links,
 * joints or gages. A plain C header, like abi.h. */
#ifndef STRAINFLOW_ROBOT_H
#define STRAINFLOW_ROBOT_H

#include <strainflow/abi.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The robot (docs/robots.md): the serial chain from the base link to the
 * end-effector centre point (EECP) as its URDF gives it, the flexible
 * links on it as the robot's sidecar file describes them, and the channel
 * layout that follows. Parsed and validated by the host; plain doubles, SI
 * units. Valid from create() to destroy().
 *
 * Growth: each array's elements are `*_stride` bytes apart, so a later
 * 2.x may append fields to an element (and sf_robot its own fields before
 * `reserved`); index the arrays with sf_robot_joint(),
 * sf_robot_flexible() and sf_robot_actuator(), never with [] alone. */
#define SF_MAX_GAGE_SETS 8

/* A flexible link's beam, in its beam frame (sf_flexible_link.beam): along
 * the beam's +x from the joint that carries it (the clamped end), gage
 * faces +y and +z; the section's sides h along the beam's y, b along its z. */
typedef struct sf_link_geometry {
  double length;                   /* L, m */
  uint32_t n_sets;                 /* gage sets of four on the link: 3 (docs/model.md) up to SF_MAX_GAGE_SETS */
  double gage_x[SF_MAX_GAGE_SETS]; /* 0 < x1 < ... < xn <= L, m from the clamped end */
  double rosette_x;                /* m */
  double h, b;                     /* section sides along the beam's y (between the +-y faces) and z, m */
  double torsion_depth; /* the twist's lever: twist rate = 2 gamma / torsion_depth (<strainflow/section.hpp>), m */
  double wall;          /* tube wall thickness, m; 0 = solid */
} sf_link_geometry;

typedef struct sf_actuator_geometry {
  double a, b; /* attachment distances from the joint, m */
  double psi0; /* included angle at zero joint angle, rad */
  double sign; /* +1: extending turns the link toward +Z; -1 toward -Z */
} sf_actuator_geometry;

typedef struct sf_material {
  double youngs_modulus, shear_modulus, poisson; /* Pa, Pa, 1 */
  double density;                                /* kg/m^3 */
} sf_material;

typedef enum sf_joint_type { SF_JOINT_FIXED = 0, SF_JOINT_REVOLUTE = 1, SF_JOINT_PRISMATIC = 2 } sf_joint_type;

typedef struct sf_joint {
  const char* name;   /* the URDF joint's name */
  const char* parent; /* its parent and child links */
  const char* child;
  uint32_t type;       /* sf_joint_type */
  double xyz[3];       /* origin in the parent link's frame, m */
  double rpy[3];       /* rad, URDF order: R = Rz(y) Ry(p) Rx(r) */
  double axis[3];      /* unit, in the joint's frame */
  const char* channel; /* its position's channel ("" for a fixed joint or a mimic) */
  int32_t on_flexible; /* the flexible link (index) whose tip carries it: its parent; -1 if rigid */
  int32_t pinned;      /* 1: it takes none of that tip's rotation about its own axis */
  /* ABI 2.3 (appended: read them through sf::limits_of(), sf::child_mass_of() and sf::mimics()). */
  int32_t limited;     /* 1: the URDF gives lower and upper (a continuous or fixed joint: 0) */
  double lower, upper; /* rad or m */
  double child_mass;   /* the child link's <inertial> mass, kg, as a point load at child_com; 0 for none, or
                          where the child is flexible (its mass is along the beam: kg_per_m) */
  double child_com[3]; /* in the child link's frame, m */
  int32_t mimic;       /* the joint (index) whose value it takes (URDF <mimic>), or -1; it has no channel */
  double mimic_multiplier, mimic_offset; /* its value = multiplier x the other's + offset */
} sf_joint;

typedef struct sf_flexible_link {
  const char* link;   /* the URDF link */
  const char* prefix; /* its channels: <prefix>_s1_g1 .. <prefix>_rn_e90, tips <prefix>_u .. */
  uint32_t joint;     /* index of the joint whose child it is */
  sf_link_geometry geometry;
  sf_material material;
  /* ABI 2.3 (appended: read them through sf::beam_of() and sf::kg_per_m()
   * of <strainflow/arm.hpp>, which give an older host's +x beam). */
  double beam[9];  /* the beam frame in the link's frame, row-major: column 0 the beam's axis, 1 its +y, 2 its +z */
  double kg_per_m; /* the mass per length that loads it: its URDF <inertial> mass over its length, or density x area */
} sf_flexible_link;

typedef struct sf_actuator {
  const char* name; /* its stroke is the channel act_<name> */
  uint32_t joint;   /* index of the revolute joint it turns */
  sf_actuator_geometry geometry;
} sf_actuator;

struct sf_robot {
  uint32_t struct_size; /* sizeof(sf_robot) as the host knows it */
  const char* name;
  const char* base_link;
  const char* eecp_link;
  double eecp_offset[3];    /* in the EECP link's frame, m */
  int32_t eecp_on_flexible; /* the flexible link the EECP is on (the last joint's child), or -1 */
  sf_material material;     /* the robot's; each flexible link has its own copy */
  uint32_t n_joints, joint_stride;
  const sf_joint* joints; /* base to EECP, in order */
  uint32_t n_flexible, flexible_stride;
  const sf_flexible_link* flexible; /* in chain order */
  uint32_t n_actuators, actuator_stride;
  const sf_actuator* actuators;
  uint32_t n_channels;
  const char* const* channels; /* the layout: "t", joints, act_*, each flexible link's strains */
  /* ABI 2.2 (in what were reserved slots: a 2.0 or 2.1 host leaves them
   * zero; read them through sf::up_of(), sf::world_frame() and
   * sf::eecp_frame() of <strainflow/arm.hpp>, which give the defaults). */
  double up[3];            /* the base link's up (against gravity): (0,0,1) or (0,1,0); zero: +z */
  const char* world_frame; /* the tf frame id of the world the base stands in; NULL: "world" */
  const char* eecp_frame;  /* the tf frame id of the EECP; NULL: "eecp" */
  void* reserved[3];
};

static inline const sf_joint* sf_robot_joint(const sf_robot* r, uint32_t i) {
  return (const sf_joint*)((const char*)r->joints + (size_t)i * r->joint_stride);
}
static inline const sf_flexible_link* sf_robot_flexible(const sf_robot* r, uint32_t i) {
  return (const sf_flexible_link*)((const char*)r->flexible + (size_t)i * r->flexible_stride);
}
static inline const sf_actuator* sf_robot_actuator(const sf_robot* r, uint32_t i) {
  return (const sf_actuator*)((const char*)r->actuators + (size_t)i * r->actuator_stride);
}

#ifdef __cplusplus
}
#endif

#endif /* STRAINFLOW_ROBOT_H */
