/* Host test of the servo bus' read path (firmware/src/dq_servo_bus.c): the READ
 * transaction's byte-wise reception and the three-servo reader, fed byte streams on a
 * simulated clock. Prints key=value lines; tests/python/test_servo_bus_read.py checks them. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dq_servo_bus.h"

static const dq_sb_servo_t SERVOS[3] = {{1, 512.0f, 1}, {2, 480.0f, -1}, {3, 530.0f, 1}};

/* A status packet of servo id with error byte err and n params into out; its size. */
static size_t status(uint8_t id, uint8_t err, const uint8_t* params, size_t n, uint8_t* out) {
  out[0] = 0xFF;
  out[1] = 0xFF;
  out[2] = id;
  out[3] = (uint8_t)(n + 2);
  out[4] = err;
  memcpy(out + 5, params, n);
  out[5 + n] = dq_sb_checksum(out + 2, n + 3);
  return n + 6;
}

/* The present position/speed/load reply of a servo. */
static size_t present(uint8_t id, uint8_t err, uint16_t pos, uint16_t speed, uint16_t load, uint8_t* out) {
  const uint8_t p[6] = {(uint8_t)(pos & 0xFF), (uint8_t)(pos >> 8), (uint8_t)(speed & 0xFF),
                        (uint8_t)(speed >> 8), (uint8_t)(load & 0xFF), (uint8_t)(load >> 8)};
  return status(id, err, p, 6, out);
}

static void put(const char* k, double v) { printf("%s=%.9g\n", k, v); }

static void put_status(const char* k, dq_sb_status_t s) { printf("%s=%s\n", k, dq_sb_status_name(s)); }

/* One transaction of servo 1 fed the stream in pieces of `chunk` bytes (0: all at once),
 * then polled at t0 + timeout. */
static dq_sb_status_t run_txn(const uint8_t* stream, size_t n, size_t chunk, dq_sb_txn_t* t) {
  dq_sb_txn_begin(t, 1, DQ_SB_ADDR_PRESENT_POSITION, 6);
  const uint32_t t0 = 4000000000u; /* near the 32-bit wrap: the deadline wraps */
  const uint32_t timeout = dq_sb_status_timeout_us(1000000u, 6, 20.0f);
  dq_sb_txn_sent(t, t0, timeout);
  dq_sb_status_t st = DQ_SB_PENDING;
  size_t at = 0;
  while (at < n && st == DQ_SB_PENDING) {
    const size_t k = chunk == 0 || chunk > n - at ? n - at : chunk;
    size_t used = 0;
    st = dq_sb_txn_feed(t, stream + at, k, &used);
    at += used;
    if (st == DQ_SB_PENDING && dq_sb_txn_poll(t, t0 + 10u) != DQ_SB_PENDING) return DQ_SB_BAD_ARGUMENT;
  }
  if (st == DQ_SB_PENDING) {
    if (dq_sb_txn_poll(t, t0 + timeout - 1u) != DQ_SB_PENDING) return DQ_SB_BAD_ARGUMENT;
    st = dq_sb_txn_poll(t, t0 + timeout);
  }
  return st;
}

int main(void) {
  uint8_t s[512];
  size_t n;
  dq_sb_txn_t t;

  /* timeout and budget at 1 Mbaud, 20 us return delay, 20 us turnaround, 100 Hz */
  printf("timeout_us=%u\n", (unsigned)dq_sb_status_timeout_us(1000000u, 6, 20.0f));
  const dq_sb_budget_t b = dq_sb_budget(1000000u, 3, 4, 6, 20.0f, 20.0f, 100.0f);
  put("budget_write_us", b.write_us);
  put("budget_read_us", b.read_us);
  put("budget_total_us", b.total_us);
  put("budget_worst_us", b.worst_us);

  /* a good reply, whole, byte by byte, in pieces of 5 */
  n = present(1, 0, 600, 17, 1024 + 300, s);
  const size_t chunks[3] = {0, 1, 5};
  const char* names[3] = {"whole", "bytewise", "split5"};
  for (int c = 0; c < 3; ++c) {
    char k[64];
    snprintf(k, sizeof k, "good_%s", names[c]);
    put_status(k, run_txn(s, n, chunks[c], &t));
    const uint8_t* p = dq_sb_txn_params(&t);
    snprintf(k, sizeof k, "good_%s_pos", names[c]);
    put(k, p[0] | p[1] << 8);
  }
  /* needed(): before anything, after the header, after 9 bytes */
  dq_sb_txn_begin(&t, 1, DQ_SB_ADDR_PRESENT_POSITION, 6);
  dq_sb_txn_sent(&t, 0, 1000);
  put("needed_0", (double)dq_sb_txn_needed(&t));
  dq_sb_txn_feed(&t, s, 4, NULL);
  put("needed_4", (double)dq_sb_txn_needed(&t));
  dq_sb_txn_feed(&t, s + 4, 5, NULL);
  put("needed_9", (double)dq_sb_txn_needed(&t));
  /* a reply followed by more bytes: the transaction takes only its own */
  {
    uint8_t two[64];
    size_t m = present(1, 0, 600, 17, 300, two);
    memcpy(two + m, two, m);
    dq_sb_txn_begin(&t, 1, DQ_SB_ADDR_PRESENT_POSITION, 6);
    size_t used = 0;
    put_status("trailing", dq_sb_txn_feed(&t, two, 2 * m, &used));
    put("trailing_used", (double)used);
  }

  /* noise before the header: random bytes, a lone 0xFF, 0xFF 0xFF with an invalid id, a
   * third 0xFF before the id, an error byte > 0x7F */
  {
    const uint8_t noise[] = {0x13, 0x00, 0xFF, 0x42, 0xFF, 0xFF, 0xFE, 0x07, 0xFF, 0xFF, 0x01, 0x08, 0x80, 0xFF};
    memcpy(s, noise, sizeof noise);
    n = sizeof noise;
    s[n++] = 0xFF; /* with the last noise byte: 0xFF 0xFF 0xFF, then the packet's own header */
    n += present(1, 0, 1023, 0, 0, s + n);
    put_status("noise", run_txn(s, n, 0, &t));
    put("noise_pos", dq_sb_txn_params(&t)[0] | dq_sb_txn_params(&t)[1] << 8);
    put("noise_dropped", t.noise);
    put_status("noise_bytewise", run_txn(s, n, 1, &t));
    put("noise_bytewise_dropped", t.noise);
  }

  /* a bad checksum ends the transaction; a flipped param bit too */
  n = present(1, 0, 600, 17, 300, s);
  s[n - 1] ^= 0x01;
  put_status("bad_checksum", run_txn(s, n, 0, &t));
  n = present(1, 0, 600, 17, 300, s);
  s[6] ^= 0x10;
  put_status("bad_param_bit", run_txn(s, n, 3, &t));

  /* a wrong id alone: skipped, then nothing: timeout; with the right reply after it: ok */
  n = present(2, 0, 600, 17, 300, s);
  put_status("wrong_id", run_txn(s, n, 0, &t));
  put("wrong_id_count", t.other_ids);
  n += present(1, 0, 601, 17, 300, s + n);
  put_status("wrong_id_then_right", run_txn(s, n, 4, &t));
  put("wrong_id_then_right_pos", dq_sb_txn_params(&t)[0] | dq_sb_txn_params(&t)[1] << 8);

  /* the echo of the READ (a transceiver whose receiver stays on), then the reply */
  dq_sb_txn_begin(&t, 1, DQ_SB_ADDR_PRESENT_POSITION, 6);
  size_t en = 0;
  memcpy(s, dq_sb_txn_packet(&t, &en), 8);
  n = en + present(1, 0, 700, 0, 5, s + en);
  put_status("echo", run_txn(s, n, 3, &t));
  put("echo_count", t.echoes);

  /* a missing reply, and a reply cut short */
  put_status("missing", run_txn(s, 0, 0, &t));
  n = present(1, 0, 600, 17, 300, s);
  put_status("short", run_txn(s, n - 3, 2, &t));
  put_status("noise_only", run_txn((const uint8_t*)"\x01\x02\x03", 3, 0, &t));

  /* each error bit: the reply is taken, its error byte surfaced */
  for (int bit = 0; bit < 7; ++bit) {
    char k[64];
    n = present(1, (uint8_t)(1u << bit), 600, 17, 300, s);
    snprintf(k, sizeof k, "error_bit%d", bit);
    put_status(k, run_txn(s, n, 0, &t));
    snprintf(k, sizeof k, "error_bit%d_byte", bit);
    put(k, t.error);
  }
  /* an instruction error without data: bad length, the error byte kept */
  n = status(1, DQ_SB_ERR_INSTRUCTION, NULL, 0, s);
  put_status("no_data", run_txn(s, n, 0, &t));
  put("no_data_error", t.error);

  /* ---- the reader: a cycle of three servos ---- */
  dq_sb_reader_t r;
  put_status("reader_init", dq_sb_reader_init(&r, SERVOS, 1000000u, 20.0f));
  const dq_sb_servo_t bad_dir[3] = {{1, 512.0f, 1}, {2, 512.0f, 0}, {3, 512.0f, 1}};
  dq_sb_reader_t r_bad;
  put_status("reader_init_bad_direction", dq_sb_reader_init(&r_bad, bad_dir, 1000000u, 20.0f));
  {
    dq_sb_reading_t none[3];
    memset(none, 0, sizeof none);
    float th[3];
    dq_sb_fresh(r.reading, 0, 25000, th, NULL);
    put("before_any_theta0_isnan", isnan(th[0]) ? 1 : 0);
  }
  uint32_t now = 1000;
  dq_sb_reader_start(&r);
  const uint16_t pos[3] = {612, 400, 530};
  const uint16_t load[3] = {512, 1024 + 256, 1023};
  for (int i = 0; i < 3; ++i) {
    size_t pn = 0;
    const uint8_t* pkt = dq_sb_reader_packet(&r, &pn);
    char k[64];
    snprintf(k, sizeof k, "cycle_packet%d_id", i);
    put(k, pkt ? pkt[2] : -1);
    snprintf(k, sizeof k, "cycle_packet%d_addr", i);
    put(k, pkt ? pkt[5] : -1);
    now += 80;
    dq_sb_reader_sent(&r, now);
    n = present(SERVOS[i].id, 0, pos[i], 0, load[i], s);
    now += 140;
    snprintf(k, sizeof k, "cycle_reply%d", i);
    put_status(k, dq_sb_reader_feed(&r, s, n, now));
  }
  put("cycle_done", dq_sb_reader_packet(&r, NULL) == NULL ? 1 : 0);
  for (int i = 0; i < 3; ++i) {
    char k[64];
    snprintf(k, sizeof k, "theta%d", i);
    put(k, r.reading[i].theta);
    snprintf(k, sizeof k, "load%d", i);
    put(k, r.reading[i].load);
    snprintf(k, sizeof k, "torque%d", i);
    put(k, r.reading[i].torque);
  }
  /* the next cycle: servo 1 answers, servo 2 is silent (timeout), servo 3 has a bad checksum */
  dq_sb_reader_start(&r);
  now += 10000;
  dq_sb_reader_sent(&r, now);
  n = present(1, DQ_SB_ERR_OVERLOAD, 613, 0, 100, s);
  dq_sb_reader_feed(&r, s, n, now + 140);
  now += 300;
  dq_sb_reader_sent(&r, now);
  put_status("cycle2_servo2_before", dq_sb_reader_poll(&r, now + dq_sb_reader_timeout_us(&r) - 1u));
  put_status("cycle2_servo2", dq_sb_reader_poll(&r, now + dq_sb_reader_timeout_us(&r)));
  now += 300;
  dq_sb_reader_sent(&r, now);
  n = present(3, 0, 531, 0, 100, s);
  s[n - 1] ^= 0xFF;
  put_status("cycle2_servo3", dq_sb_reader_feed(&r, s, n, now + 140));
  const uint32_t t_end = now + 140;
  put("stats_cycles", r.stats.cycles);
  put("stats_reads", r.stats.reads);
  put("stats_ok", r.stats.ok);
  put("stats_timeouts", r.stats.timeouts);
  put("stats_bad_checksums", r.stats.bad_checksums);
  put("stats_servo_errors", r.stats.servo_errors);
  put("stats_overload", r.stats.error_bit[5]);
  put("stats_last_error", r.stats.last_error);
  put("theta0_cycle2", r.reading[0].theta);
  /* ages: servo 1 fresh, servos 2 and 3 hold the first cycle's reading, 10.6 ms older */
  float th[3], tq[3];
  dq_sb_fresh(r.reading, t_end, 25000u, th, tq);
  for (int i = 0; i < 3; ++i) {
    char k[64];
    snprintf(k, sizeof k, "fresh25_theta%d", i);
    put(k, th[i]);
    snprintf(k, sizeof k, "fresh25_torque%d", i);
    put(k, tq[i]);
  }
  dq_sb_fresh(r.reading, t_end, 5000u, th, tq);
  for (int i = 0; i < 3; ++i) {
    char k[64];
    snprintf(k, sizeof k, "fresh5_isnan%d", i);
    put(k, isnan(th[i]) && isnan(tq[i]) ? 1 : 0);
  }
  dq_sb_fresh(r.reading, t_end + 30000u, 25000u, th, NULL);
  put("stale_all_nan", isnan(th[0]) && isnan(th[1]) && isnan(th[2]) ? 1 : 0);

  /* the exchange */
  dq_sb_exchange_t x;
  memset(&x, 0, sizeof x);
  dq_sb_reading_t got[3];
  put("exchange_empty", dq_sb_exchange_take(&x, got));
  dq_sb_exchange_publish(&x, r.reading);
  put("exchange_take1", dq_sb_exchange_take(&x, got));
  put("exchange_theta0_1", got[0].theta);
  dq_sb_reading_t other[3];
  memcpy(other, r.reading, sizeof other);
  other[0].theta = 0.25f;
  dq_sb_exchange_publish(&x, other);
  dq_sb_exchange_publish(&x, other);
  other[0].theta = 0.5f;
  dq_sb_exchange_publish(&x, other);
  put("exchange_take2", dq_sb_exchange_take(&x, got));
  put("exchange_theta0_2", got[0].theta);
  put("exchange_seq", x.seq);
  return 0;
}
