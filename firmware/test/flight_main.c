/* The smallest flight image: what the flight code costs in flash and RAM (firmware/report).
 * Parameters from the ground (at DQ_VECTORS_ADDR, as the test image), then the
 * controller loop: sensors in, rotor commands and the servo goal packet out. The
 * volatile buffers stand for the drivers. */
#include <stddef.h>
#include <string.h>

#include "dq_flight.h"
#include "dq_servo_bus.h"
#include "vectors.h"

volatile dq_sensors_t dq_io_sensors;
volatile dq_setpoints_t dq_io_setpoints;
volatile dq_commands_t dq_io_commands;
volatile uint8_t dq_io_bus[32];
volatile uint32_t dq_io_bus_len;

int main(void) {
  const dq_vec_header_t* h = (const dq_vec_header_t*)DQ_VECTORS_ADDR;
  static dq_params_t p;
  memcpy(&p, (const uint8_t*)DQ_VECTORS_ADDR + h->sec[0].offset, sizeof p);
  if (dq_fc_init(&p) != DQ_OK) return 1;
  const dq_sb_servo_t servos[3] = {{1, 512.0f, 1}, {2, 512.0f, 1}, {3, 512.0f, 1}};
  const float rate[3] = {13.2f, 13.2f, 13.2f};
  for (uint32_t k = 0; k < 10; ++k) {
    dq_sensors_t s;
    dq_setpoints_t sp;
    memcpy(&s, (const void*)&dq_io_sensors, sizeof s);
    memcpy(&sp, (const void*)&dq_io_setpoints, sizeof sp);
    dq_commands_t c;
    dq_fc_step(0.002f, &s, &sp, &c);
    memcpy((void*)&dq_io_commands, &c, sizeof c);
    if (c.servo_tick) {
      uint8_t pkt[32];
      size_t n = 0;
      if (dq_sb_goal_packet(servos, c.theta_cmd, rate, pkt, sizeof pkt, &n, NULL) == DQ_SB_OK) {
        for (size_t i = 0; i < n; ++i) dq_io_bus[i] = pkt[i];
        dq_io_bus_len = (uint32_t)n;
      }
    }
  }
  return 0;
}
