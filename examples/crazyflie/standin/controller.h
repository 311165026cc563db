/* Stand-in for the Crazyflie firmware's out-of-tree controller declarations, read from
 * bitcraze/crazyflie-firmware 2026.08-2-g2a18fc29 (commit 2a18fc299d7b),
 * src/modules/interface/controller/controller.h (declared there under CONFIG_CONTROLLER_OOT).
 * In the firmware, delete this directory (see stabilizer_types.h here). */
#ifndef __CONTROLLER_H__
#define __CONTROLLER_H__

#include "stabilizer_types.h"

void controllerOutOfTreeInit(void);
bool controllerOutOfTreeTest(void);
void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep);

#endif /* __CONTROLLER_H__ */
