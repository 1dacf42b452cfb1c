/* Servo bus driver for the Delta's Dynamixel RX-24F (Dynamixel Protocol 1.0 over
 * half-duplex RS-485). Plain C99, no heap: every packet is built into a buffer
 * the caller owns.
 *
 * Protocol 1.0 packet:  0xFF 0xFF id length instruction params... checksum
 *   length   = number of params + 2
 *   checksum = ~(id + length + instruction + sum of params) & 0xFF
 * Status packet:        0xFF 0xFF id length error params... checksum
 *   error bits: input voltage, angle limit, overheating, range, checksum,
 *   overload, instruction (bits 0..6).
 * Multi-byte values are little-endian.
 *
 * Joint convention (docs/firmware.md): the RX-24F reads 0..1023 ticks over
 * 0..300 deg; servo i's tick at our joint angle theta_i is
 *   tick = zero_tick_i + direction_i * theta_i * (1023 / 300 deg)
 * with zero_tick_i the tick at theta_i = 0 (upper arm radial, horizontal) and
 * direction_i = +1 when the servo's tick grows as the arm moves down.
 */
#ifndef DQ_SERVO_BUS_H
#define DQ_SERVO_BUS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
  DQ_SB_INST_PING = 0x01,
  DQ_SB_INST_READ = 0x02,
  DQ_SB_INST_WRITE = 0x03,
  DQ_SB_INST_SYNC_WRITE = 0x83,
  DQ_SB_BROADCAST_ID = 0xFE,
  DQ_SB_MAX_PACKET = 143,  /* the RX-24F's receive buffer */
  /* RX-24F control table */
  DQ_SB_ADDR_RETURN_DELAY = 5,
  DQ_SB_ADDR_GOAL_POSITION = 30,
  DQ_SB_ADDR_MOVING_SPEED = 32,
  DQ_SB_ADDR_PRESENT_POSITION = 36,
  DQ_SB_ADDR_PRESENT_SPEED = 38,
  DQ_SB_ADDR_PRESENT_LOAD = 40,
  /* status error bits */
  DQ_SB_ERR_VOLTAGE = 1 << 0,
  DQ_SB_ERR_ANGLE_LIMIT = 1 << 1,
  DQ_SB_ERR_OVERHEATING = 1 << 2,
  DQ_SB_ERR_RANGE = 1 << 3,
  DQ_SB_ERR_CHECKSUM = 1 << 4,
  DQ_SB_ERR_OVERLOAD = 1 << 5,
  DQ_SB_ERR_INSTRUCTION = 1 << 6,
  /* the error bits that say the servo did not take the packet as sent (a checksum it
     computed otherwise, an instruction it does not know): the status' data is not an
     answer to it, so a reader rejects it */
  DQ_SB_ERR_REJECTED = DQ_SB_ERR_CHECKSUM | DQ_SB_ERR_INSTRUCTION
};

/* Outcome of the driver's calls. */
typedef enum {
  DQ_SB_OK = 0,
  DQ_SB_BAD_ARGUMENT,   /* id > 253, length 0 or > 4, value too wide, no buffer */
  DQ_SB_BUFFER_SMALL,   /* the packet does not fit the caller's buffer */
  DQ_SB_SHORT_PACKET,   /* fewer bytes than the header or the length field says */
  DQ_SB_BAD_HEADER,     /* does not start with 0xFF 0xFF */
  DQ_SB_BAD_CHECKSUM,
  DQ_SB_BAD_LENGTH,     /* length field < 2 */
  DQ_SB_WRONG_ID,       /* a status from another servo than asked */
  DQ_SB_TIMEOUT,        /* no (whole) status within the timeout */
  DQ_SB_SERVO_ERROR,    /* the status' error byte is not 0 (see its bits) */
  DQ_SB_PENDING         /* a transaction still waiting for its reply */
} dq_sb_status_t;

const char* dq_sb_status_name(dq_sb_status_t s);

/* Checksum of a packet's id..last param bytes: ~(sum) & 0xFF. */
uint8_t dq_sb_checksum(const uint8_t* from_id, size_t n);

/* Instruction packet with n params into out (cap bytes); *len = its size. */
dq_sb_status_t dq_sb_instruction(uint8_t id, uint8_t instruction, const uint8_t* params, size_t n, uint8_t* out,
                                 size_t cap, size_t* len);

/* READ of `length` bytes at `address` from servo `id`. */
dq_sb_status_t dq_sb_read(uint8_t id, uint8_t address, uint8_t length, uint8_t* out, size_t cap, size_t* len);

/* SYNC WRITE (broadcast) of one `length`-byte value (1..4, little-endian) per
 * servo at `address`. */
dq_sb_status_t dq_sb_sync_write(uint8_t address, uint8_t length, const uint8_t* ids, const uint32_t* values,
                                size_t n_servos, uint8_t* out, size_t cap, size_t* len);

/* Parses a status packet of exactly n bytes (a status starts at packet[0]).
 * On DQ_SB_OK: id, error byte, params (pointer into packet), their count. */
dq_sb_status_t dq_sb_parse_status(const uint8_t* packet, size_t n, uint8_t* id, uint8_t* error,
                                  const uint8_t** params, size_t* n_params);

/* Per-servo calibration in our joint convention. */
typedef struct {
  uint8_t id;
  float zero_tick;  /* tick at theta = 0 */
  int8_t direction; /* +1 or -1 */
} dq_sb_servo_t;

#define DQ_SB_TICKS_PER_RAD (1023.0f / (300.0f * 3.14159265358979f / 180.0f))
#define DQ_SB_TICK_MAX 1023u
/* RX-24F moving speed: 0.111 rpm per tick (1..1023; 0 means no speed limit). */
#define DQ_SB_SPEED_RAD_S_PER_TICK (0.111f * 2.0f * 3.14159265358979f / 60.0f)

/* Goal tick for joint angle theta [rad], rounded and clamped to 0..1023
 * (*clamped set when it was out of range; may be NULL). */
uint16_t dq_sb_angle_to_tick(const dq_sb_servo_t* s, float theta, int* clamped);
/* Joint angle [rad] of a present-position tick. */
float dq_sb_tick_to_angle(const dq_sb_servo_t* s, uint16_t tick);
/* Moving-speed value for a joint speed limit [rad/s] (1..1023). */
uint16_t dq_sb_speed_to_ticks(float rate);
/* Present load: signed fraction of the maximum torque, in our joint direction
 * (bit 10 of the register is the servo's CW direction). */
float dq_sb_load_fraction(const dq_sb_servo_t* s, uint16_t raw);

/* The three Delta servos' goal positions and moving speeds in one SYNC WRITE
 * (address 30, 4 bytes per servo). */
dq_sb_status_t dq_sb_goal_packet(const dq_sb_servo_t servos[3], const float theta[3], const float rate_limit[3],
                                 uint8_t* out, size_t cap, size_t* len, int* clamped);

/* Bus-time budget of one servo cycle at `baud` (8N1: 10 bits a byte): the goal
 * SYNC WRITE, then for each of n servos a READ of `read_length` bytes and its
 * status after the servo's return delay. Times in microseconds. */
typedef struct {
  float write_us;       /* the goal sync write and its turnaround */
  float read_us;        /* all reads: instruction + return delay + status + turnaround */
  float total_us;
  float share;          /* total / period at `rate_hz` */
  float worst_us;       /* every reply missing: the write, then each READ and its timeout */
  float worst_share;
} dq_sb_budget_t;
/* turnaround_us: per packet, the master's time from one packet's end to the next's start
 * (driver enable released after the last stop bit, the task waking, the next packet). */
dq_sb_budget_t dq_sb_budget(uint32_t baud, unsigned n_servos, unsigned write_length, unsigned read_length,
                            float return_delay_us, float turnaround_us, float rate_hz);

/* Timeout of a status reply with n_params params at `baud`, counted from the last stop bit
 * of the instruction: the servo's return delay, the status' bytes (6 + n_params), and a
 * margin of 2 characters (gaps between the servo's bytes) and 100 us (the servo's own
 * processing before its return delay starts). Microseconds. */
uint32_t dq_sb_status_timeout_us(uint32_t baud, size_t n_params, float return_delay_us);

/* ---- READ transaction: byte-wise reception of one status packet --------------------------
 * The caller sends the READ (dq_sb_txn_begin builds it), tells when its last byte is out
 * (dq_sb_txn_sent: the clock of the timeout starts), then feeds whatever bytes the UART
 * delivered, in any pieces (dq_sb_txn_feed), and polls the clock (dq_sb_txn_poll).
 * Reception:
 *   - bytes before a 0xFF 0xFF header are noise (counted, dropped);
 *   - a header is checked as the SDK does (id <= 0xFD, length 2..DQ_SB_MAX_PACKET-4, error
 *     byte < 0x80); a bad one drops its first byte and the search resumes after it;
 *   - a whole packet equal to the instruction sent is its echo (a transceiver whose receiver
 *     stays on): skipped, counted;
 *   - a whole packet with a good checksum from another id (a late reply of an earlier
 *     transaction): skipped, counted, reception goes on until the deadline;
 *   - a bad checksum ends the transaction (DQ_SB_BAD_CHECKSUM: the servo sends one status);
 *   - the right id with another number of params than asked: DQ_SB_BAD_LENGTH (the error
 *     byte is kept: an instruction or checksum error may come without data);
 *   - the deadline passed with part of a packet in: DQ_SB_SHORT_PACKET, with nothing (or
 *     noise only): DQ_SB_TIMEOUT;
 *   - DQ_SB_OK or DQ_SB_SERVO_ERROR (error byte not 0) with the params. The reader takes a
 *     status with error bits as a reading (the position is measured whatever the servo
 *     complains of), except with the checksum or instruction bit: the servo did not take
 *     the READ as sent. */
typedef struct {
  uint8_t id;                    /* the servo asked */
  uint8_t n_params;              /* params asked for */
  uint8_t inst[8];               /* the READ sent (its echo is recognised) */
  uint8_t started;               /* dq_sb_txn_sent was called */
  uint32_t deadline_us;
  uint8_t buf[DQ_SB_MAX_PACKET]; /* the packet in progress, from its header */
  size_t n;                      /* bytes in buf */
  dq_sb_status_t result;         /* DQ_SB_PENDING until the transaction ends */
  uint8_t error;                 /* the status' error byte (final results) */
  uint32_t noise, echoes, other_ids; /* bytes dropped before a header, echoes, other ids' packets */
} dq_sb_txn_t;

/* Starts a READ of `length` bytes at `address` from servo `id` (builds the packet). */
dq_sb_status_t dq_sb_txn_begin(dq_sb_txn_t* t, uint8_t id, uint8_t address, uint8_t length);
/* The READ packet to send. */
const uint8_t* dq_sb_txn_packet(const dq_sb_txn_t* t, size_t* n);
/* The READ's last byte is out at now_us: the reply is due within timeout_us. */
void dq_sb_txn_sent(dq_sb_txn_t* t, uint32_t now_us, uint32_t timeout_us);
/* Bytes still needed for a whole status at the least (0 once the transaction ended): what
 * the caller can ask the UART for without reading past the reply. */
size_t dq_sb_txn_needed(const dq_sb_txn_t* t);
/* Feeds n received bytes; *used (may be NULL) is how many were taken (the rest belongs after
 * the end). Returns DQ_SB_PENDING or the final result. */
dq_sb_status_t dq_sb_txn_feed(dq_sb_txn_t* t, const uint8_t* data, size_t n, size_t* used);
/* Checks the clock: DQ_SB_PENDING before the deadline (unsigned, wraps), else the final
 * result (DQ_SB_TIMEOUT or DQ_SB_SHORT_PACKET when nothing whole came). */
dq_sb_status_t dq_sb_txn_poll(dq_sb_txn_t* t, uint32_t now_us);
/* The params of a final DQ_SB_OK / DQ_SB_SERVO_ERROR (n_params of them). */
const uint8_t* dq_sb_txn_params(const dq_sb_txn_t* t);

/* ---- The servos' present state, read after each goal write -------------------------------
 * Dynamixel Protocol 1.0 on the RX series has no BULK READ (the MX series' 0x92) nor SYNC
 * READ (Protocol 2.0): each servo is asked in turn with its own READ, here one READ of the
 * 6 bytes at 36 (present position 36-37, present speed 38-39, present load 40-41). */
#define DQ_SB_PRESENT_LENGTH 6u
/* RX-24F stall torque: 2.6 N m at 12 V (ROBOTIS datasheet). The present load is the
 * servo's estimate from its motor current, as a fraction of this maximum (1023 = 100 %).
 * The one definition of the figure: _D the double the simulator's servo model takes
 * (plant/include/dqp/servo.hpp: its stall torque and present-load full scale), the float
 * the firmware computes with (== 2.6f). */
#define DQ_SB_RX24F_STALL_TORQUE_NM_D 2.6
#define DQ_SB_RX24F_STALL_TORQUE_NM ((float)DQ_SB_RX24F_STALL_TORQUE_NM_D)

typedef struct {
  float theta;           /* joint angle [rad], our convention (dq_sb_tick_to_angle) */
  float load;            /* present load, signed fraction of the maximum torque along +theta */
  float torque;          /* the same in N m (load * DQ_SB_RX24F_STALL_TORQUE_NM) */
  uint16_t position_raw; /* ticks */
  uint16_t speed_raw;
  uint16_t load_raw;     /* bits 0..9 magnitude, bit 10 clockwise */
  uint8_t error;         /* the status' error byte */
  uint8_t valid;         /* a reading has arrived */
  uint32_t t_us;         /* when its status was complete */
} dq_sb_reading_t;

typedef struct {
  uint32_t cycles;        /* read cycles started */
  uint32_t reads;         /* READ transactions ended */
  uint32_t ok;            /* readings taken (with or without error bits) */
  uint32_t timeouts, short_packets, bad_checksums, bad_lengths, wrong_ids, echoes, noise_bytes;
  uint32_t servo_errors;  /* statuses with an error byte */
  uint32_t rejected;      /* statuses with the checksum or instruction bit: not a reading */
  uint32_t error_bit[7];  /* how often each error bit was seen (voltage .. instruction) */
  uint8_t last_error;     /* the error bits of the last status seen, per servo OR'd: bits 0..6 */
} dq_sb_stats_t;

typedef struct {
  dq_sb_servo_t servo[3];
  float return_delay_us[3]; /* each servo's return delay time (control table 5: 2 us a unit) */
  uint32_t baud;
  unsigned current;         /* index of the servo being read, 3 when the cycle's reads are done */
  dq_sb_txn_t txn;
  dq_sb_reading_t reading[3];
  dq_sb_stats_t stats;
} dq_sb_reader_t;

/* servos' ids and calibration, the bus' baud rate, the servos' return delay [us]. */
dq_sb_status_t dq_sb_reader_init(dq_sb_reader_t* r, const dq_sb_servo_t servos[3], uint32_t baud,
                                 float return_delay_us);
/* Starts the cycle's reads (after the goal SYNC WRITE, which has no reply). */
void dq_sb_reader_start(dq_sb_reader_t* r);
/* The READ to send next, NULL when the cycle's reads are done. */
const uint8_t* dq_sb_reader_packet(const dq_sb_reader_t* r, size_t* n);
/* Its last byte went out at now_us (the per-reply timeout starts). */
void dq_sb_reader_sent(dq_sb_reader_t* r, uint32_t now_us);
/* The current reply's timeout [us] (dq_sb_status_timeout_us of its servo). */
uint32_t dq_sb_reader_timeout_us(const dq_sb_reader_t* r);
/* Bytes to ask the UART for (0: nothing pending). */
size_t dq_sb_reader_needed(const dq_sb_reader_t* r);
/* Feeds received bytes at now_us; on the reply's end records the reading or the failure,
 * counts it, and moves to the next servo. Returns DQ_SB_PENDING or the reply's result. */
dq_sb_status_t dq_sb_reader_feed(dq_sb_reader_t* r, const uint8_t* data, size_t n, uint32_t now_us);
/* Checks the current reply's deadline at now_us (as dq_sb_reader_feed on its end). */
dq_sb_status_t dq_sb_reader_poll(dq_sb_reader_t* r, uint32_t now_us);

/* The readings as the controller takes them at now_us: theta [rad] and torque [N m] of each
 * servo, NaN when there is no reading or it is older than max_age_us (the controller then
 * runs without it). Either output may be NULL. */
void dq_sb_fresh(const dq_sb_reading_t reading[3], uint32_t now_us, uint32_t max_age_us, float theta[3],
                 float torque[3]);

/* ---- Single-writer exchange of the readings (bus task -> controller) ----------------------
 * Two slots and a sequence number: the writer fills the slot not published, then publishes
 * it by incrementing seq (slot seq & 1 is the latest). The reader copies the published slot
 * and checks that seq did not move meanwhile (a writer preempting a reader on another core,
 * or a reader preempting the writer twice over): no lock, no waiting, bounded retries. */
typedef struct {
  volatile uint32_t seq;
  dq_sb_reading_t slot[2][3];
} dq_sb_exchange_t;

void dq_sb_exchange_publish(dq_sb_exchange_t* x, const dq_sb_reading_t reading[3]);
/* 1 and the latest readings, or 0 (nothing published yet, or no consistent copy in 3 tries). */
int dq_sb_exchange_take(const dq_sb_exchange_t* x, dq_sb_reading_t reading[3]);

#ifdef __cplusplus
}
#endif

#endif /* DQ_SERVO_BUS_H */
