/* SPDX-License-Identifier: Apache-2.0 */
/* The robot of ABI 1.x: the reference paper's arm (docs/model.md sections
 * 1, 5 and 7) as a struct of named links. A plugin built for 1.x received
 * it as `const sf_robot*`; the host of 2.0 still hands it to such plugins,
 * built from the 2.0 robot, when the arm has this shape. Plugins of 2.0
 * written for this arm alone get it from the host's adapter
 * (strainflow/robot.hpp). The layout is frozen: it is 1.x's. */
#ifndef STRAINFLOW_PAPER_ARM_H
#define STRAINFLOW_PAPER_ARM_H

#include <strainflow/robot.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sf_paper_arm {
  uint32_t struct_size; /* sizeof(sf_paper_arm) */
  double base[3];       /* pB in the arm plane P, m */
  sf_link_geometry link2, link3;
  double ee_length;     /* L4, m */
  double ee_angle;      /* phi3 - phi2, rad */
  int32_t joint2_rigid; /* 0: pinned in the arm plane (default), 1: rigid */
  sf_actuator_geometry act_ab, act_de;
  double youngs_modulus, shear_modulus, poisson; /* simulation only */
  double density;                                /* kg/m^3, simulation only */
  double reserved[16];
} sf_paper_arm;

#ifdef __cplusplus
}
#endif

#endif /* STRAINFLOW_PAPER_ARM_H */
