/* Dynamixel Protocol 1.0 servo bus driver (firmware/include/dq_servo_bus.h). */
#include "dq_servo_bus.h"

#include <string.h>

const char* dq_sb_status_name(dq_sb_status_t s) {
  switch (s) {
    case DQ_SB_OK: return "ok";
    case DQ_SB_BAD_ARGUMENT: return "bad argument";
    case DQ_SB_BUFFER_SMALL: return "buffer too small";
    case DQ_SB_SHORT_PACKET: return "short packet";
    case DQ_SB_BAD_HEADER: return "wrong header";
    case DQ_SB_BAD_CHECKSUM: return "bad checksum";
    case DQ_SB_BAD_LENGTH: return "bad length field";
    case DQ_SB_WRONG_ID: return "status from another id";
    case DQ_SB_TIMEOUT: return "timeout";
    case DQ_SB_SERVO_ERROR: return "servo reported an error";
  }
  return "unknown";
}

uint8_t dq_sb_checksum(const uint8_t* from_id, size_t n) {
  unsigned sum = 0;
  for (size_t i = 0; i < n; ++i) sum += from_id[i];
  return (uint8_t)(~sum & 0xFFu);
}

dq_sb_status_t dq_sb_instruction(uint8_t id, uint8_t instruction, const uint8_t* params, size_t n, uint8_t* out,
                                 size_t cap, size_t* len) {
  if (!out || !len || (n > 0 && !params) || id > DQ_SB_BROADCAST_ID) return DQ_SB_BAD_ARGUMENT;
  const size_t total = n + 6;
  if (total > DQ_SB_MAX_PACKET) return DQ_SB_BAD_ARGUMENT;
  if (total > cap) return DQ_SB_BUFFER_SMALL;
  out[0] = 0xFF;
  out[1] = 0xFF;
  out[2] = id;
  out[3] = (uint8_t)(n + 2);
  out[4] = instruction;
  if (n) memcpy(out + 5, params, n);
  out[5 + n] = dq_sb_checksum(out + 2, n + 3);
  *len = total;
  return DQ_SB_OK;
}

dq_sb_status_t dq_sb_read(uint8_t id, uint8_t address, uint8_t length, uint8_t* out, size_t cap, size_t* len) {
  if (id >= DQ_SB_BROADCAST_ID || length == 0) return DQ_SB_BAD_ARGUMENT;
  const uint8_t params[2] = {address, length};
  return dq_sb_instruction(id, DQ_SB_INST_READ, params, 2, out, cap, len);
}

dq_sb_status_t dq_sb_sync_write(uint8_t address, uint8_t length, const uint8_t* ids, const uint32_t* values,
                                size_t n_servos, uint8_t* out, size_t cap, size_t* len) {
  if (!ids || !values || !out || !len || length == 0 || length > 4 || n_servos == 0) return DQ_SB_BAD_ARGUMENT;
  const size_t n = 2 + n_servos * (1u + length);
  if (n + 6 > DQ_SB_MAX_PACKET) return DQ_SB_BAD_ARGUMENT;
  if (n + 6 > cap) return DQ_SB_BUFFER_SMALL;
  /* the params go straight into the packet: header first, then fill */
  uint8_t* p = out + 5;
  p[0] = address;
  p[1] = length;
  size_t k = 2;
  for (size_t s = 0; s < n_servos; ++s) {
    if (ids[s] >= DQ_SB_BROADCAST_ID) return DQ_SB_BAD_ARGUMENT;
    if (length < 4 && (values[s] >> (8u * length)) != 0) return DQ_SB_BAD_ARGUMENT;
    p[k++] = ids[s];
    for (unsigned b = 0; b < length; ++b) p[k++] = (uint8_t)((values[s] >> (8u * b)) & 0xFFu);
  }
  out[0] = 0xFF;
  out[1] = 0xFF;
  out[2] = DQ_SB_BROADCAST_ID;
  out[3] = (uint8_t)(n + 2);
  out[4] = DQ_SB_INST_SYNC_WRITE;
  out[5 + n] = dq_sb_checksum(out + 2, n + 3);
  *len = n + 6;
  return DQ_SB_OK;
}

dq_sb_status_t dq_sb_parse_status(const uint8_t* packet, size_t n, uint8_t* id, uint8_t* error,
                                  const uint8_t** params, size_t* n_params) {
  if (!packet) return DQ_SB_BAD_ARGUMENT;
  if (n < 6) return DQ_SB_SHORT_PACKET;
  if (packet[0] != 0xFF || packet[1] != 0xFF) return DQ_SB_BAD_HEADER;
  const size_t length = packet[3];
  if (length < 2) return DQ_SB_BAD_LENGTH;
  if (n < length + 4) return DQ_SB_SHORT_PACKET;
  if (n > length + 4) return DQ_SB_BAD_LENGTH;
  if (dq_sb_checksum(packet + 2, length + 1) != packet[length + 3]) return DQ_SB_BAD_CHECKSUM;
  if (id) *id = packet[2];
  if (error) *error = packet[4];
  if (params) *params = packet + 5;
  if (n_params) *n_params = length - 2;
  return DQ_SB_OK;
}

uint16_t dq_sb_angle_to_tick(const dq_sb_servo_t* s, float theta, int* clamped) {
  float t = s->zero_tick + (float)s->direction * theta * DQ_SB_TICKS_PER_RAD;
  int c = 0;
  if (!(t >= 0.0f)) { /* also NaN */
    t = 0.0f;
    c = 1;
  }
  if (t > (float)DQ_SB_TICK_MAX) {
    t = (float)DQ_SB_TICK_MAX;
    c = 1;
  }
  if (clamped) *clamped = c;
  return (uint16_t)(t + 0.5f);
}

float dq_sb_tick_to_angle(const dq_sb_servo_t* s, uint16_t tick) {
  return (float)s->direction * ((float)tick - s->zero_tick) / DQ_SB_TICKS_PER_RAD;
}

uint16_t dq_sb_speed_to_ticks(float rate) {
  float t = rate / DQ_SB_SPEED_RAD_S_PER_TICK;
  if (!(t >= 1.0f)) t = 1.0f; /* 0 would mean "no limit" */
  if (t > 1023.0f) t = 1023.0f;
  return (uint16_t)(t + 0.5f);
}

float dq_sb_load_fraction(const dq_sb_servo_t* s, uint16_t raw) {
  const float mag = (float)(raw & 0x3FFu) / 1023.0f;
  const float ccw = (raw & 0x400u) ? -mag : mag; /* bit 10: clockwise */
  return (float)s->direction * ccw;
}

dq_sb_status_t dq_sb_goal_packet(const dq_sb_servo_t servos[3], const float theta[3], const float rate_limit[3],
                                 uint8_t* out, size_t cap, size_t* len, int* clamped) {
  uint8_t ids[3];
  uint32_t values[3];
  int any = 0;
  for (int i = 0; i < 3; ++i) {
    int c = 0;
    const uint32_t pos = dq_sb_angle_to_tick(&servos[i], theta[i], &c);
    const uint32_t spd = dq_sb_speed_to_ticks(rate_limit[i]);
    any |= c;
    ids[i] = servos[i].id;
    values[i] = pos | (spd << 16); /* goal position (30..31), moving speed (32..33) */
  }
  if (clamped) *clamped = any;
  return dq_sb_sync_write(DQ_SB_ADDR_GOAL_POSITION, 4, ids, values, 3, out, cap, len);
}

dq_sb_budget_t dq_sb_budget(uint32_t baud, unsigned n_servos, unsigned write_length, unsigned read_length,
                            float return_delay_us, float rate_hz) {
  const float byte_us = 10.0f * 1.0e6f / (float)baud;
  const unsigned write_bytes = 6u + 2u + n_servos * (1u + write_length);
  const unsigned read_bytes = 8u;                 /* READ instruction */
  const unsigned status_bytes = 6u + read_length; /* status with the data */
  dq_sb_budget_t b;
  b.write_us = (float)write_bytes * byte_us;
  b.read_us = (float)n_servos * ((float)(read_bytes + status_bytes) * byte_us + return_delay_us);
  b.total_us = b.write_us + b.read_us;
  b.share = b.total_us * 1.0e-6f * rate_hz;
  return b;
}

uint32_t dq_sb_status_timeout_us(uint32_t baud, size_t n_params, float return_delay_us) {
  const float byte_us = 10.0f * 1.0e6f / (float)baud;
  return (uint32_t)((float)(6u + n_params + 2u) * byte_us + return_delay_us + 100.0f);
}

dq_sb_status_t dq_sb_read_transaction(const dq_sb_port_t* port, uint8_t id, uint8_t address, uint8_t length,
                                      uint32_t timeout_us, uint8_t* data, uint8_t* error) {
  if (!port || !port->write || !port->read || !data) return DQ_SB_BAD_ARGUMENT;
  uint8_t pkt[8];
  size_t n = 0;
  dq_sb_status_t st = dq_sb_read(id, address, length, pkt, sizeof pkt, &n);
  if (st != DQ_SB_OK) return st;
  if (port->write(port->ctx, pkt, n) != 0) return DQ_SB_TIMEOUT;
  uint8_t rx[DQ_SB_MAX_PACKET];
  const size_t want = 6u + length;
  if (want > sizeof rx) return DQ_SB_BAD_ARGUMENT;
  const size_t got = port->read(port->ctx, rx, want, timeout_us);
  if (got < want) return got == 0 ? DQ_SB_TIMEOUT : DQ_SB_SHORT_PACKET;
  uint8_t rid = 0, err = 0;
  const uint8_t* params = NULL;
  size_t np = 0;
  st = dq_sb_parse_status(rx, got, &rid, &err, &params, &np);
  if (st != DQ_SB_OK) return st;
  if (rid != id) return DQ_SB_WRONG_ID;
  if (np != length) return DQ_SB_BAD_LENGTH;
  memcpy(data, params, length);
  if (error) *error = err;
  return err ? DQ_SB_SERVO_ERROR : DQ_SB_OK;
}
