/*
 * sattree_reference.h: the reference combined system (satdyn.h's sat_params) as a
 * description of the general tree core (sattree.h's st_params), in C: what
 * plant/robot.py from_parameters and plant/ctree.py to_st_params do in Python,
 * field for field and in the same order (docs/reference-model.md §1-5).
 *
 *   - every standard D-H row T = Rz(q + off) Tz(d) Tx(a) Rx(alpha) is a revolute joint
 *     in URDF form: its origin is C_prev Rz(off) with C = Tz(d) Tx(a) Rx(alpha) of the
 *     previous row (the chain's mount for the first), its axis z; the row's body (given
 *     in {i} = L_i C_i) is carried into the link frame L_i;
 *   - joints: Arm-a's 7 rows, then Arm-b's 60 rows in chain order (segment s, universal
 *     joint j: pitch, yaw); in each segment the first universal joint's two rows are
 *     independent and every other row mimics them (multiplier 1, offset 0), so the
 *     joint coordinates are satdyn's q[17] = [qa1..qa7, p1, y1, ..., p5, y5];
 *   - the target is merged into Arm-a's link 7 and the camera into Arm-b's last link
 *     (paper Eq. 18-19) by sat_model_init (satdyn_model.c), whose checks run first;
 *   - frames: ST_REF_ARM_A_TIP (Arm-a's {7}), ST_REF_TARGET (the target's centroid
 *     frame), ST_REF_ARM_B_TIP (Arm-b's last D-H frame), ST_REF_ARM_B_MONITORING (the
 *     camera's optical centre, x = optical axis); link 0 is the base, its frame at
 *     the base CoM;
 *   - every joint is prescribed.
 *
 * Needs satdyn.h and sattree.h (the latter with ST_MAX_JOINTS >= ST_REF_N_JOINTS and
 * ST_MAX_FRAMES >= ST_REF_N_FRAMES, checked at run time). The Python binding is
 * plant/ctree.py reference_st_params; the CombinedSystem plant FMU calls it
 * (fmu_src/plant_fmu/core_reference.h).
 */
#ifndef SATTREE_REFERENCE_H
#define SATTREE_REFERENCE_H

#include <stddef.h>

#include "satdyn.h"
#include "sattree.h"

#define ST_REF_N_JOINTS (SAT_NA + SAT_NB_ROWS)
#define ST_REF_N_FRAMES 4
/* the named frames, in order (their core frame index is ST_REF_N_JOINTS + 1 + the frame's) */
enum { ST_REF_ARM_A_TIP = 0, ST_REF_TARGET = 1, ST_REF_ARM_B_TIP = 2, ST_REF_ARM_B_MONITORING = 3 };

/* Fills out (every field; its unused capacity zeroed) from the reference parameters.
 * Returns 0, or non-zero with a message in msg (msg_len bytes, NUL-terminated; msg may
 * be NULL): sat_model_init's, naming the sat_params field (e.g. "arm_a_link[3].mass =
 * -1: must be > 0"), or the capacity of this build of the tree core. */
SATTREE_API int st_params_from_reference(const sat_params *reference, st_params *out, char *msg, size_t msg_len);

#endif
