#pragma once
// Everything of the firmware component (mqrbf::firmware: no heap, no exceptions, no
// dependency but the compiler): the trajectory blob and its evaluator, the control loop
// and the CANopen master for CiA 402 drives. One header per concept below; include
// those where compile time matters.

#include "mqrbf/approach.hpp"
#include "mqrbf/blob.hpp"
#include "mqrbf/bus_load.hpp"
#include "mqrbf/canopen/cia402.hpp"
#include "mqrbf/canopen/cob_id.hpp"
#include "mqrbf/canopen/drive_setup.hpp"
#include "mqrbf/canopen/emcy.hpp"
#include "mqrbf/canopen/master.hpp"
#include "mqrbf/canopen/nmt.hpp"
#include "mqrbf/canopen/pdo.hpp"
#include "mqrbf/canopen/sdo.hpp"
#include "mqrbf/canopen/sync.hpp"
#include "mqrbf/control_loop.hpp"
#include "mqrbf/drive_units.hpp"
#include "mqrbf/evaluator.hpp"
#include "mqrbf/jerk_profile.hpp"
#include "mqrbf/setpoint_source.hpp"
#include "mqrbf/status.hpp"
#include "mqrbf/stop_ramp.hpp"
