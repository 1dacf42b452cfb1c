/* Dynamixel Protocol 1.0 servo bus driver (firmware/include/dq_servo_bus.h). */
#include "dq_servo_bus.h"

#include <math.h>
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
    case DQ_SB_PENDING: return "pending";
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
                            float return_delay_us, float turnaround_us, float rate_hz) {
  const float byte_us = 10.0f * 1.0e6f / (float)baud;
  const unsigned write_bytes = 6u + 2u + n_servos * (1u + write_length);
  const unsigned read_bytes = 8u;                 /* READ instruction */
  const unsigned status_bytes = 6u + read_length; /* status with the data */
  dq_sb_budget_t b;
  b.write_us = (float)write_bytes * byte_us + turnaround_us;
  b.read_us =
      (float)n_servos * ((float)(read_bytes + status_bytes) * byte_us + return_delay_us + turnaround_us);
  b.total_us = b.write_us + b.read_us;
  b.share = b.total_us * 1.0e-6f * rate_hz;
  const float timeout_us = (float)dq_sb_status_timeout_us(baud, read_length, return_delay_us);
  b.worst_us = b.write_us + (float)n_servos * ((float)read_bytes * byte_us + timeout_us + turnaround_us);
  b.worst_share = b.worst_us * 1.0e-6f * rate_hz;
  return b;
}

uint32_t dq_sb_status_timeout_us(uint32_t baud, size_t n_params, float return_delay_us) {
  const float byte_us = 10.0f * 1.0e6f / (float)baud;
  return (uint32_t)((float)(6u + n_params + 2u) * byte_us + return_delay_us + 100.0f);
}

/* ---- READ transaction ---------------------------------------------------------------------- */

dq_sb_status_t dq_sb_txn_begin(dq_sb_txn_t* t, uint8_t id, uint8_t address, uint8_t length) {
  if (!t || length == 0 || 6u + (size_t)length > DQ_SB_MAX_PACKET) return DQ_SB_BAD_ARGUMENT;
  memset(t, 0, sizeof *t);
  size_t n = 0;
  const dq_sb_status_t st = dq_sb_read(id, address, length, t->inst, sizeof t->inst, &n);
  if (st != DQ_SB_OK) return st;
  t->id = id;
  t->n_params = length;
  t->result = DQ_SB_PENDING;
  return DQ_SB_OK;
}

const uint8_t* dq_sb_txn_packet(const dq_sb_txn_t* t, size_t* n) {
  if (n) *n = sizeof t->inst;
  return t->inst;
}

void dq_sb_txn_sent(dq_sb_txn_t* t, uint32_t now_us, uint32_t timeout_us) {
  t->started = 1;
  t->deadline_us = now_us + timeout_us;
}

size_t dq_sb_txn_needed(const dq_sb_txn_t* t) {
  if (t->result != DQ_SB_PENDING) return 0;
  const size_t whole = t->n >= 4 ? (size_t)t->buf[3] + 4u : 6u + t->n_params;
  return whole > t->n ? whole - t->n : 1u;
}

/* Drops the candidate's first byte and everything up to the next 0xFF (noise). */
static void drop_first(dq_sb_txn_t* t) {
  size_t k = 1;
  while (k < t->n && t->buf[k] != 0xFF) ++k;
  t->noise += (uint32_t)k;
  memmove(t->buf, t->buf + k, t->n - k);
  t->n -= k;
}

/* The candidate's bytes so far can start a status packet (the SDK's checks). */
static int plausible(const dq_sb_txn_t* t) {
  const uint8_t* b = t->buf;
  if (t->n >= 1 && b[0] != 0xFF) return 0;
  if (t->n >= 2 && b[1] != 0xFF) return 0;
  if (t->n >= 3 && b[2] > 0xFD) return 0;
  if (t->n >= 4 && (b[3] < 2 || (size_t)b[3] + 4u > DQ_SB_MAX_PACKET)) return 0;
  if (t->n >= 5 && b[4] > 0x7F) return 0;
  return 1;
}

/* A whole packet is in buf: ends the transaction or discards it (echo, other id). */
static void whole_packet(dq_sb_txn_t* t) {
  const size_t len = t->n;
  if (len == sizeof t->inst && memcmp(t->buf, t->inst, len) == 0) {
    ++t->echoes;
    t->n = 0;
    return;
  }
  if (dq_sb_checksum(t->buf + 2, len - 3) != t->buf[len - 1]) {
    t->result = DQ_SB_BAD_CHECKSUM;
    return;
  }
  if (t->buf[2] != t->id) {
    ++t->other_ids;
    t->n = 0;
    return;
  }
  t->error = t->buf[4];
  if (len - 6u != t->n_params)
    t->result = DQ_SB_BAD_LENGTH;
  else
    t->result = t->error ? DQ_SB_SERVO_ERROR : DQ_SB_OK;
}

dq_sb_status_t dq_sb_txn_feed(dq_sb_txn_t* t, const uint8_t* data, size_t n, size_t* used) {
  size_t i = 0;
  while (i < n && t->result == DQ_SB_PENDING) {
    const uint8_t b = data[i++];
    if (t->n == 0 && b != 0xFF) {
      ++t->noise;
      continue;
    }
    t->buf[t->n++] = b;
    while (t->n > 0 && !plausible(t)) drop_first(t);
    if (t->n >= 4 && t->n == (size_t)t->buf[3] + 4u) whole_packet(t);
  }
  if (used) *used = i;
  return t->result;
}

dq_sb_status_t dq_sb_txn_poll(dq_sb_txn_t* t, uint32_t now_us) {
  if (t->result == DQ_SB_PENDING && t->started && (int32_t)(now_us - t->deadline_us) >= 0)
    t->result = t->n > 0 ? DQ_SB_SHORT_PACKET : DQ_SB_TIMEOUT;
  return t->result;
}

const uint8_t* dq_sb_txn_params(const dq_sb_txn_t* t) { return t->buf + 5; }

/* ---- Present state of the three servos ------------------------------------------------------ */

dq_sb_status_t dq_sb_reader_init(dq_sb_reader_t* r, const dq_sb_servo_t servos[3], uint32_t baud,
                                 float return_delay_us) {
  if (!r || !servos || baud == 0 || !(return_delay_us >= 0.0f && return_delay_us <= 508.0f))
    return DQ_SB_BAD_ARGUMENT;
  memset(r, 0, sizeof *r);
  for (int i = 0; i < 3; ++i) {
    if (servos[i].id >= DQ_SB_BROADCAST_ID || (servos[i].direction != 1 && servos[i].direction != -1))
      return DQ_SB_BAD_ARGUMENT;
    r->servo[i] = servos[i];
    r->return_delay_us[i] = return_delay_us;
    r->reading[i].theta = r->reading[i].load = r->reading[i].torque = NAN;
  }
  r->baud = baud;
  r->current = 3;
  return DQ_SB_OK;
}

static void begin_current(dq_sb_reader_t* r) {
  if (r->current < 3)
    (void)dq_sb_txn_begin(&r->txn, r->servo[r->current].id, DQ_SB_ADDR_PRESENT_POSITION, DQ_SB_PRESENT_LENGTH);
}

void dq_sb_reader_start(dq_sb_reader_t* r) {
  ++r->stats.cycles;
  r->current = 0;
  begin_current(r);
}

const uint8_t* dq_sb_reader_packet(const dq_sb_reader_t* r, size_t* n) {
  if (r->current >= 3) {
    if (n) *n = 0;
    return NULL;
  }
  return dq_sb_txn_packet(&r->txn, n);
}

uint32_t dq_sb_reader_timeout_us(const dq_sb_reader_t* r) {
  const unsigned i = r->current < 3 ? r->current : 0;
  return dq_sb_status_timeout_us(r->baud, DQ_SB_PRESENT_LENGTH, r->return_delay_us[i]);
}

void dq_sb_reader_sent(dq_sb_reader_t* r, uint32_t now_us) {
  if (r->current < 3) dq_sb_txn_sent(&r->txn, now_us, dq_sb_reader_timeout_us(r));
}

size_t dq_sb_reader_needed(const dq_sb_reader_t* r) { return r->current < 3 ? dq_sb_txn_needed(&r->txn) : 0; }

static void count_error(dq_sb_stats_t* s, uint8_t error) {
  if (!error) return;
  ++s->servo_errors;
  s->last_error |= error;
  for (int b = 0; b < 7; ++b)
    if (error >> b & 1u) ++s->error_bit[b];
}

/* The current transaction ended at now_us: its reading or its failure, then the next servo. */
static void finish(dq_sb_reader_t* r, uint32_t now_us) {
  const dq_sb_txn_t* t = &r->txn;
  dq_sb_stats_t* s = &r->stats;
  ++s->reads;
  s->echoes += t->echoes;
  s->wrong_ids += t->other_ids;
  s->noise_bytes += t->noise;
  if (r->current == 0) s->last_error = 0;
  switch (t->result) {
    case DQ_SB_OK:
    case DQ_SB_SERVO_ERROR: {
      if (t->error & DQ_SB_ERR_REJECTED) {
        /* the servo did not take our READ as sent: its data is not the present state */
        ++s->rejected;
        count_error(s, t->error);
        break;
      }
      const uint8_t* p = dq_sb_txn_params(t);
      dq_sb_reading_t* rd = &r->reading[r->current];
      const dq_sb_servo_t* sv = &r->servo[r->current];
      rd->position_raw = (uint16_t)(p[0] | p[1] << 8);
      rd->speed_raw = (uint16_t)(p[2] | p[3] << 8);
      rd->load_raw = (uint16_t)(p[4] | p[5] << 8);
      rd->error = t->error;
      rd->theta = dq_sb_tick_to_angle(sv, rd->position_raw);
      rd->load = dq_sb_load_fraction(sv, rd->load_raw);
      rd->torque = rd->load * DQ_SB_RX24F_STALL_TORQUE_NM;
      rd->valid = 1;
      rd->t_us = now_us;
      ++s->ok;
      count_error(s, t->error);
      break;
    }
    case DQ_SB_BAD_LENGTH:
      ++s->bad_lengths;
      count_error(s, t->error);
      break;
    case DQ_SB_BAD_CHECKSUM: ++s->bad_checksums; break;
    case DQ_SB_SHORT_PACKET: ++s->short_packets; break;
    default: ++s->timeouts; break;
  }
  ++r->current;
  begin_current(r);
}

dq_sb_status_t dq_sb_reader_feed(dq_sb_reader_t* r, const uint8_t* data, size_t n, uint32_t now_us) {
  if (r->current >= 3) return DQ_SB_BAD_ARGUMENT;
  const dq_sb_status_t st = dq_sb_txn_feed(&r->txn, data, n, NULL);
  if (st != DQ_SB_PENDING) finish(r, now_us);
  return st;
}

dq_sb_status_t dq_sb_reader_poll(dq_sb_reader_t* r, uint32_t now_us) {
  if (r->current >= 3) return DQ_SB_BAD_ARGUMENT;
  const dq_sb_status_t st = dq_sb_txn_poll(&r->txn, now_us);
  if (st != DQ_SB_PENDING) finish(r, now_us);
  return st;
}

void dq_sb_fresh(const dq_sb_reading_t reading[3], uint32_t now_us, uint32_t max_age_us, float theta[3],
                 float torque[3]) {
  for (int i = 0; i < 3; ++i) {
    const dq_sb_reading_t* rd = &reading[i];
    const int fresh = rd->valid && (uint32_t)(now_us - rd->t_us) <= max_age_us;
    if (theta) theta[i] = fresh ? rd->theta : NAN;
    if (torque) torque[i] = fresh ? rd->torque : NAN;
  }
}

/* ---- Exchange -------------------------------------------------------------------------------- */

void dq_sb_exchange_publish(dq_sb_exchange_t* x, const dq_sb_reading_t reading[3]) {
  const uint32_t next = x->seq + 1u;
  memcpy(x->slot[next & 1u], reading, sizeof x->slot[0]);
  __sync_synchronize(); /* the slot is written before it is published */
  x->seq = next;
}

int dq_sb_exchange_take(const dq_sb_exchange_t* x, dq_sb_reading_t reading[3]) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    const uint32_t s1 = x->seq;
    if (s1 == 0) return 0;
    __sync_synchronize();
    memcpy(reading, (const void*)x->slot[s1 & 1u], sizeof x->slot[0]);
    __sync_synchronize();
    if (x->seq == s1) return 1; /* not rewritten while copied */
  }
  return 0;
}
