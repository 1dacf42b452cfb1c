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
  DQ_SB_ERR_INSTRUCTION = 1 << 6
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
  DQ_SB_SERVO_ERROR     /* the status' error byte is not 0 (see its bits) */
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
  float write_us;       /* the goal sync write */
  float read_us;        /* all reads, instruction + return delay + status */
  float total_us;
  float share;          /* total / period at `rate_hz` */
} dq_sb_budget_t;
dq_sb_budget_t dq_sb_budget(uint32_t baud, unsigned n_servos, unsigned write_length, unsigned read_length,
                            float return_delay_us, float rate_hz);

/* The transport a READ transaction uses: write all bytes; read up to n bytes
 * within timeout_us, returning how many arrived (the port's own clock). */
typedef struct {
  void* ctx;
  int (*write)(void* ctx, const uint8_t* data, size_t n);
  size_t (*read)(void* ctx, uint8_t* data, size_t n, uint32_t timeout_us);
} dq_sb_port_t;

/* Timeout for a status of n_params params at `baud`: its bytes' time, the
 * return delay, and a margin of 2 bytes and 100 us. */
uint32_t dq_sb_status_timeout_us(uint32_t baud, size_t n_params, float return_delay_us);

/* READ transaction: sends the read, waits for the status, checks it (id,
 * checksum, error byte) and copies `length` params to data.
 * DQ_SB_SERVO_ERROR still fills data and *error. */
dq_sb_status_t dq_sb_read_transaction(const dq_sb_port_t* port, uint8_t id, uint8_t address, uint8_t length,
                                      uint32_t timeout_us, uint8_t* data, uint8_t* error);

#ifdef __cplusplus
}
#endif

#endif /* DQ_SERVO_BUS_H */
