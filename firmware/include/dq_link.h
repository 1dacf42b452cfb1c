/* The processor-in-the-loop link (plain C99, no heap): frames between the
 * simulator and the flight image over a UART.
 *
 * A frame on the wire is COBS(payload || crc16) followed by one 0x00
 * delimiter. crc16 is CRC-16/CCITT-FALSE (polynomial 0x1021, initial 0xFFFF,
 * no reflection, no final xor) of the payload, little-endian; Python's
 * binascii.crc_hqx(payload, 0xFFFF) is the same function. A payload starts
 * with a 4-byte header (its type, three zero bytes); the rest are
 * little-endian 32-bit words (uint32 or IEEE float).
 *
 *   image -> host  HELLO   version, sizeof(dq_params_t)             (after the UART is on)
 *   host -> image  PARAMS  dq_params_t                               -> INIT_REPLY
 *   image -> host  INIT_REPLY  dq_error_t, SysTick ticks of 200000 instructions
 *   host -> image  STEP    seq, dt, dq_sensors_t, dq_setpoints_t     -> COMMANDS
 *   image -> host  COMMANDS seq, dq_error_t, SysTick ticks of the step,
 *                  omega[4], omega_norm[4], theta_cmd[3], servo_tick, flags,
 *                  torque_baseline_B[3], torque_ff_B[3], torque_l1_B[3], torque_cmd_B[3],
 *                  thrust_cmd, att_cmd[3], l1_sigma[2], ctf_arm_B[3]
 *   host -> image  QUIT    (the image exits through semihosting, code 0)
 *   image -> host  LINK_ERROR  dq_link_error_t (a frame it could not use)
 */
#ifndef DQ_LINK_H
#define DQ_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "dq_flight.h"

#ifdef __cplusplus
extern "C" {
#endif

#define DQ_LINK_VERSION 1u
#define DQ_LINK_MAX_PAYLOAD 2048u
/* COBS adds one byte per 254 and one; the CRC two. */
#define DQ_LINK_MAX_FRAME (DQ_LINK_MAX_PAYLOAD + 2u + (DQ_LINK_MAX_PAYLOAD + 2u) / 254u + 2u)

enum {
  DQ_LINK_PARAMS = 0x01,
  DQ_LINK_STEP = 0x02,
  DQ_LINK_QUIT = 0x03,
  DQ_LINK_HELLO = 0x80,
  DQ_LINK_INIT_REPLY = 0x81,
  DQ_LINK_COMMANDS = 0x82,
  DQ_LINK_ERROR = 0x83
};

typedef enum {
  DQ_LINK_OK = 0,
  DQ_LINK_BAD_COBS = 1,    /* a zero code byte or a block past the end */
  DQ_LINK_BAD_CRC = 2,
  DQ_LINK_BAD_LENGTH = 3,  /* shorter than header + CRC, or not the type's length */
  DQ_LINK_BAD_TYPE = 4,
  DQ_LINK_OVERFLOW = 5,    /* longer than DQ_LINK_MAX_FRAME before its delimiter */
  DQ_LINK_NOT_INITIALISED = 6 /* STEP before a successful PARAMS */
} dq_link_error_t;

/* The words of a COMMANDS payload after its header (the layout above). */
#define DQ_LINK_COMMAND_WORDS (3u + 4u + 4u + 3u + 1u + 1u + 12u + 1u + 3u + 2u + 3u)

/* Fills w[DQ_LINK_COMMAND_WORDS] from one step's commands and telemetry (floats as
 * their bits); the image's reply and the host's float reference share it. */
void dq_link_pack_commands(uint32_t seq, uint32_t error, uint32_t ticks, const dq_commands_t* c,
                           const dq_telemetry_t* t, uint32_t* w);

uint16_t dq_link_crc16(const uint8_t* p, size_t n, uint16_t crc);

/* COBS-encodes n bytes into out (capacity cap, no delimiter); returns the length or 0 if it does not fit. */
size_t dq_link_cobs_encode(const uint8_t* in, size_t n, uint8_t* out, size_t cap);

/* Decodes a COBS block (delimiter removed) into out; returns the length, or 0 on a malformed block. */
size_t dq_link_cobs_decode(const uint8_t* in, size_t n, uint8_t* out, size_t cap);

#ifdef __cplusplus
}
#endif

#endif /* DQ_LINK_H */
