// C++ side of the C interface, for hosts that hold core parameters (the Python
// bindings, tools that write parameters for the microcontroller): core structs
// to their C form. Not part of the C interface (dq_flight.h).
#pragma once

#include "dq/flight_controller.hpp"
#include "dq_flight.h"

// Every field but l1_design (left as it is).
void dq_fc_params_from_core(const dq::FlightControllerParams& p, dq_params_t* out);
// The matrices the L1 update uses, in float (column-major).
void dq_fc_design_from_core(const dq::L1Design& d, dq_l1_design_t* out);
