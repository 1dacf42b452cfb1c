/* Layout of the test-vector blob (written by firmware/tools/vectors.py with the
 * host build, loaded by QEMU at DQ_VECTORS_ADDR). Little-endian 32-bit words. */
#ifndef DQ_TEST_VECTORS_H
#define DQ_TEST_VECTORS_H

#include <stdint.h>

#define DQ_VECTORS_ADDR 0x08080000u
#define DQ_VECTORS_MAGIC 0x31565144u /* "DQV1" */
#define DQ_VECTORS_MAX_SECTIONS 8

enum {
  DQ_SEC_PARAMS = 1,  /* dq_params_t, raw */
  DQ_SEC_IK = 2,      /* p[3] -> theta[3], status */
  DQ_SEC_FK = 3,      /* theta[3] -> p[3], status */
  DQ_SEC_JAC = 4,     /* theta[3] -> J[9] (column-major), status */
  DQ_SEC_REACT = 5,   /* p, v, a, g_D -> torque_D, force_D, status */
  DQ_SEC_SERVO = 6,   /* servo-bus packets */
  DQ_SEC_FLIGHT = 7,  /* recorded closed-loop flight: sensors, setpoints -> commands, telemetry */
  DQ_SEC_FLIGHT_ARM = 8 /* the same with the arm feedforward on: dq_params_t, then its records */
};

typedef struct {
  uint32_t kind, count, offset, record_words; /* offset in bytes from the blob start */
  float rtol, atol;                           /* |got - want| <= atol + rtol |want| */
  float rtol2, atol2;                         /* DQ_SEC_FLIGHT_ARM: for its own outputs (want[24..30]) */
} dq_vec_section_t;

typedef struct {
  uint32_t magic, total_bytes, n_sections, params_bytes;
  dq_vec_section_t sec[DQ_VECTORS_MAX_SECTIONS];
} dq_vec_header_t;

/* DQ_SEC_SERVO record (64 words). */
enum { DQ_SERVO_GOAL = 1, DQ_SERVO_READ = 2, DQ_SERVO_PARSE = 3, DQ_SERVO_SYNC = 4 };
typedef struct {
  uint32_t type;
  uint32_t in_u[8];     /* GOAL: ids; READ: id, address, length; SYNC: address, length, n, ids[5] */
  float in_f[9];        /* GOAL: theta[3], rate[3], zero_tick[3] */
  int32_t in_dir[3];    /* GOAL: directions */
  uint32_t in_values[5];/* SYNC: values */
  uint32_t n_in;        /* PARSE: packet bytes */
  uint8_t in_bytes[64];
  uint32_t want_status; /* dq_sb_status_t */
  uint32_t want_n;      /* bytes out (GOAL, READ, SYNC) or params (PARSE) */
  uint32_t want_id, want_error;
  uint8_t want_bytes[64];
} dq_vec_servo_t;

/* DQ_SEC_FLIGHT record. */
#define DQ_FLIGHT_OUT_FLOATS 24
typedef struct {
  float dt;
  float sensors[15];   /* dq_sensors_t */
  float setpoints[20]; /* dq_setpoints_t */
  float want[DQ_FLIGHT_OUT_FLOATS]; /* omega 4, omega_norm 4, theta_cmd 3, torque_cmd 3, thrust 1, att_cmd 3,
                                       torque_ff 3, torque_l1 3 */
  uint32_t want_flags;
} dq_vec_flight_t;

/* DQ_SEC_FLIGHT_ARM record (after the section's dq_params_t). */
#define DQ_FLIGHT_ARM_OUT_FLOATS 31
typedef struct {
  float dt;
  float sensors[15];   /* dq_sensors_t */
  float setpoints[20]; /* dq_setpoints_t */
  float arm[15];       /* dq_arm_inputs_t */
  float want[DQ_FLIGHT_ARM_OUT_FLOATS]; /* as dq_vec_flight_t, then force_ff_B 3, payload mass 1, theta_offset 3 */
  uint32_t want_flags;
} dq_vec_flight_arm_t;

#endif
