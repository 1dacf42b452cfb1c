/* The processor-in-the-loop link (dq_link.h): the COMMANDS layout, CRC-16/CCITT-FALSE and COBS. */
#include "dq_link.h"

#include <string.h>

void dq_link_pack_commands(uint32_t seq, uint32_t error, uint32_t ticks, const dq_commands_t* c,
                           const dq_telemetry_t* t, uint32_t* w) {
  uint32_t* p = w;
  *p++ = seq;
  *p++ = error;
  *p++ = ticks;
  memcpy(p, c->omega, 16), p += 4;
  memcpy(p, c->omega_norm, 16), p += 4;
  memcpy(p, c->theta_cmd, 12), p += 3;
  *p++ = c->servo_tick;
  *p++ = t->flags;
  memcpy(p, t->torque_baseline_B, 12), p += 3;
  memcpy(p, t->torque_ff_B, 12), p += 3;
  memcpy(p, t->torque_l1_B, 12), p += 3;
  memcpy(p, t->torque_cmd_B, 12), p += 3;
  memcpy(p, &t->thrust_cmd, 4), p += 1;
  memcpy(p, t->att_cmd, 12), p += 3;
  memcpy(p, t->l1_sigma, 8), p += 2;
  memcpy(p, t->ctf_arm_B, 12), p += 3;
}

/* CRC-16/CCITT-FALSE a byte at a time from a table of the 256 byte values' remainders
 * (built once, on the first call): about 6 instructions a byte against some 40 bit by
 * bit; the link checks every frame both ways. */
static uint16_t crc_table[256];
static int crc_table_ready;

static void crc_table_build(void) {
  for (unsigned v = 0; v < 256u; ++v) {
    uint16_t crc = (uint16_t)(v << 8);
    for (int b = 0; b < 8; ++b) crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
    crc_table[v] = crc;
  }
  crc_table_ready = 1;
}

uint16_t dq_link_crc16(const uint8_t* p, size_t n, uint16_t crc) {
  if (!crc_table_ready) crc_table_build();
  for (size_t i = 0; i < n; ++i) crc = (uint16_t)((crc << 8) ^ crc_table[((crc >> 8) ^ p[i]) & 0xFFu]);
  return crc;
}

size_t dq_link_cobs_encode(const uint8_t* in, size_t n, uint8_t* out, size_t cap) {
  size_t code_at = 0, o = 1;
  uint8_t code = 1;
  if (cap == 0) return 0;
  for (size_t i = 0; i < n; ++i) {
    if (in[i] != 0) {
      if (o >= cap) return 0;
      out[o++] = in[i];
      ++code;
    }
    if (in[i] == 0 || code == 0xFF) {
      out[code_at] = code;
      code = 1;
      code_at = o;
      if (o >= cap) return 0;
      ++o;
    }
  }
  out[code_at] = code;
  return o;
}

size_t dq_link_cobs_decode(const uint8_t* in, size_t n, uint8_t* out, size_t cap) {
  size_t i = 0, o = 0;
  while (i < n) {
    const uint8_t code = in[i++];
    if (code == 0 || i + code - 1u > n) return 0;
    for (uint8_t k = 1; k < code; ++k) {
      if (o >= cap) return 0;
      out[o++] = in[i++];
    }
    if (code != 0xFF && i < n) {
      if (o >= cap) return 0;
      out[o++] = 0;
    }
  }
  return o;
}
