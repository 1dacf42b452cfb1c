/* deltaquad flight controller, C interface (plain C99: no C++ type crosses it).
 *
 * The core's FlightController (core/include/dq/flight_controller.hpp) behind
 * four calls, for any C caller: the Crazyflie app (firmware/crazyflie/), the
 * emulated test image, a processor-in-the-loop harness.
 *
 *   dq_params_t p;  dq_fc_reference_params(&p);  (or fill it from the ground)
 *   dq_error_t e = dq_fc_init(&p);                 (DQ_OK or what is wrong)
 *   every 1/att_rate_hz:  dq_fc_step(dt, &sensors, &setpoints, &commands);
 *   dq_fc_telemetry(&telemetry);                   (of the last step)
 *
 * Units SI, angles in radians, frames as in docs/conventions: world W z up,
 * body B x forward, y left, z up; the Delta base frame D parallel to B at
 * quad.delta_mount_B. Matrices are stored column-major (Eigen's default).
 * One controller instance (static storage, no heap). Not reentrant: call it
 * from one task.
 */
#ifndef DQ_FLIGHT_H
#define DQ_FLIGHT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  float kp, ki, kd;               /* >= 0: [out/err], [out/(err s)], [out/(err/s)] */
  float tau_d, i_limit, out_limit; /* > 0: [s], [out], [out] */
} dq_pid_params_t;

/* The L1 design of one axis, made on the ground by the core's l1_design (in
 * double; the microcontroller has no double precision): the matrices the
 * update uses. */
typedef struct {
  float K[36];                              /* 6x6 */
  float eAT[36];                            /* 6x6, e^{A_m Ts} */
  float PhiBr[6], PhiBm[6], PhiBum[30];     /* 6x1, 6x1, 6x5 */
  float Fc[4], Gc[2], Hc[2];                /* C(s): 2x2, 2x1, 1x2 */
  float Fu[25], Gu[25], Hu[5], Du[5];       /* C H1^-1 H2: 5x5, 5x5, 1x5, 1x5 */
  float motor_alpha;                        /* 1 - exp(-Ts / motor_tau) */
  float Ts, u_limit;                        /* [s], [N m]: equal l1.Ts, l1.u_limit */
} dq_l1_design_t;

typedef struct {
  struct {
    float mass;              /* airframe [kg] */
    float inertia[3];        /* principal, about the CoM [kg m^2] */
    float arm_length;        /* CoM to rotor axis [m] */
    float k_F, k_Q;          /* [N/(rad/s)^2], [N m/(rad/s)^2] */
    float omega_max, omega_min; /* rotor speed limit, idle [rad/s] */
    float motor_tau;         /* [s] */
    float delta_mount_B[3];  /* Delta base origin in B [m] (the CTF's and the hold's) */
  } quad;
  float inertia_total[3];    /* airframe + arm at rest, for the L1 [kg m^2] */
  dq_pid_params_t att_angle[3]; /* roll, pitch, yaw: rad -> rad/s */
  dq_pid_params_t att_rate[3];  /* rad/s -> N m */
  struct {
    dq_pid_params_t axis[3]; /* x, y, z of W: m -> m/s^2 */
    float mass, gravity;     /* [kg], [m/s^2] */
    float tilt_max;          /* (0, pi/2) [rad] */
    float thrust_max;        /* [N] */
  } position;
  struct {
    float omega_c, leak, u_limit, Ts; /* [rad/s], [rad/s], [N m], [s] */
  } l1;
  struct {
    float omega_n, zeta, rate_max, acc_max; /* the servo model of the CTF */
  } servo;
  struct {
    float base_radius, platform_radius, upper_arm, lower_arm; /* [m] */
    float theta_min, theta_max, passive_max;                  /* [rad] */
  } delta;                   /* geometry (CTF and end-effector hold) */
  struct {
    float upper_arm_mass, upper_arm_com, upper_arm_inertia; /* [kg], [m], [kg m^2] about the axis */
    float lower_link_mass, lower_link_inertia;              /* one parallelogram [kg], [kg m^2] */
    float platform_mass, payload_mass;                      /* [kg] */
    float payload_offset[3];                                /* [m], D axes */
  } arm;                     /* the controller's arm model */
  uint8_t ctf_model;         /* 0 full, 1 lumped, 2 thesis */
  uint8_t ctf_inertia_cancellation;
  float ctf_torque_limit;    /* [N m] */
  float ee_max_correction;   /* [m], 0: unlimited */
  float att_rate_hz, pos_rate_hz, servo_rate_hz; /* [Hz] */
  float sensor_timeout;      /* [s] */
  uint8_t enable_position, enable_ctf, enable_l1, enable_ee_hold;
  dq_l1_design_t l1_design[2]; /* roll, pitch */
  /* The arm feedforward around the CTF (core/include/dq/arm_feedforward.hpp): preview of
   * the arm reference, servo feedback, payload estimate, the arm's force into the position
   * loop. Checked only when one of the four switches is on (zeros are fine otherwise).
   * An ideal servo (the thesis' assumption) is the servo model here and in servo (omega_n
   * of the ideal loop, zeta 1), its lead 2 / omega_n as servo_lead, and servo_rate_hz =
   * att_rate_hz (the goal sent every step). */
  struct {
    float omega_n, zeta, rate_max, acc_max; /* the identified servo model, used with servo feedback
                                               [rad/s], [-], [rad/s], [rad/s^2] */
    float preview_lead;      /* the feedforward is evaluated this far ahead of the servos [s] */
    float servo_lead;        /* the servo goal leads the reference by this much [s] */
    float feedback_latency;  /* age of a present-position reading when it arrives [s] */
    float feedback_rate;     /* bandwidth of the offset observer [1/s] */
    float offset_max;        /* |joint offset| bound [rad] */
    float payload_max;       /* upper bound of the payload estimate [kg] */
    float payload_tau;       /* low-pass of the residual torque [s] */
    float payload_forget;    /* RLS forgetting time constant [s] */
    float payload_sigma_m;   /* prior std of the payload mass [kg] */
    float payload_sigma_mc;  /* prior std of m c_x, m c_y [kg m] (0: offset not estimated) */
    float payload_offset_max; /* |c| bound [m] */
    float static_rate;       /* quasi-static below this joint and body rate [rad/s] */
  } arm_ff;
  uint8_t enable_preview;          /* use dq_arm_inputs_t.theta_ahead while finite */
  uint8_t enable_servo_feedback;   /* correct the CTF's joint model with dq_arm_inputs_t.theta_meas */
  uint8_t enable_payload_estimate; /* estimate the payload and feed it into the CTF model */
  uint8_t enable_force_ff;         /* the arm's reaction force into the position loop */
  uint8_t enable_com_hold;         /* hold the vehicle's centre of mass through the arm's moves */
  float com_hold_tau;              /* low-pass of the arm's centre-of-mass share [s] (> 0 when on) */
} dq_params_t;

/* What dq_fc_init found wrong: one code per parameter (group). */
typedef enum {
  DQ_OK = 0,
  DQ_ERR_NULL,                 /* a null pointer */
  DQ_ERR_QUAD_MASS,
  DQ_ERR_QUAD_INERTIA,         /* each > 0 and a physical tensor (triangle inequality) */
  DQ_ERR_QUAD_ARM_LENGTH,
  DQ_ERR_QUAD_K_F,
  DQ_ERR_QUAD_K_Q,
  DQ_ERR_QUAD_OMEGA_MAX,
  DQ_ERR_QUAD_OMEGA_MIN,       /* 0 <= omega_min < omega_max */
  DQ_ERR_QUAD_MOTOR_TAU,
  DQ_ERR_QUAD_DELTA_MOUNT,
  DQ_ERR_INERTIA_TOTAL,
  DQ_ERR_ATT_ANGLE_ROLL, DQ_ERR_ATT_ANGLE_PITCH, DQ_ERR_ATT_ANGLE_YAW,
  DQ_ERR_ATT_RATE_ROLL, DQ_ERR_ATT_RATE_PITCH, DQ_ERR_ATT_RATE_YAW,
  DQ_ERR_POS_X, DQ_ERR_POS_Y, DQ_ERR_POS_Z,
  DQ_ERR_POS_MASS,
  DQ_ERR_POS_GRAVITY,
  DQ_ERR_POS_TILT_MAX,
  DQ_ERR_POS_THRUST_MAX,
  DQ_ERR_L1_OMEGA_C,
  DQ_ERR_L1_LEAK,
  DQ_ERR_L1_U_LIMIT,
  DQ_ERR_L1_TS,                /* > 0 and 1 / att_rate_hz */
  DQ_ERR_SERVO,                /* omega_n, zeta, rate_max, acc_max > 0 */
  DQ_ERR_DELTA_LENGTHS,        /* base, platform radius, arms > 0, the link reaches */
  DQ_ERR_DELTA_THETA_LIMITS,   /* theta_min < theta_max */
  DQ_ERR_DELTA_PASSIVE_MAX,    /* (0, pi/2] */
  DQ_ERR_ARM_MASSES,           /* > 0 (payload >= 0) */
  DQ_ERR_ARM_UPPER_INERTIA,    /* >= upper_arm_mass upper_arm_com^2 */
  DQ_ERR_ARM_LOWER_INERTIA,    /* >= 0 */
  DQ_ERR_ARM_PAYLOAD_OFFSET,
  DQ_ERR_CTF_MODEL,
  DQ_ERR_CTF_TORQUE_LIMIT,
  DQ_ERR_EE_MAX_CORRECTION,
  DQ_ERR_RATES,                /* att_rate_hz, pos_rate_hz, servo_rate_hz > 0 */
  DQ_ERR_SENSOR_TIMEOUT,
  DQ_ERR_L1_DESIGN_ROLL,       /* non-finite, or Ts / u_limit differ from l1 */
  DQ_ERR_L1_DESIGN_PITCH,
  DQ_ERR_REJECTED,             /* the core refused a combination the checks above passed */
  DQ_ERR_NOT_INITIALISED,      /* dq_fc_step before a successful dq_fc_init */
  /* arm_ff (checked when enable_preview, enable_servo_feedback, enable_payload_estimate
   * or enable_force_ff is on) */
  DQ_ERR_FF_OMEGA_N, DQ_ERR_FF_ZETA, DQ_ERR_FF_RATE_MAX, DQ_ERR_FF_ACC_MAX, /* > 0 */
  DQ_ERR_FF_PREVIEW_LEAD,      /* >= 0 */
  DQ_ERR_FF_SERVO_LEAD,        /* >= 0 */
  DQ_ERR_FF_FEEDBACK_LATENCY,  /* >= 0 */
  DQ_ERR_FF_FEEDBACK_RATE,     /* > 0 */
  DQ_ERR_FF_OFFSET_MAX,        /* >= 0 */
  DQ_ERR_FF_PAYLOAD_MAX,       /* > 0 */
  DQ_ERR_FF_PAYLOAD_TAU,       /* > 0 */
  DQ_ERR_FF_PAYLOAD_FORGET,    /* > 0 */
  DQ_ERR_FF_PAYLOAD_SIGMA_M,   /* > 0 */
  DQ_ERR_FF_PAYLOAD_SIGMA_MC,  /* >= 0 */
  DQ_ERR_FF_PAYLOAD_OFFSET_MAX, /* >= 0 */
  DQ_ERR_FF_STATIC_RATE,       /* > 0 */
  DQ_ERR_FF_HORIZON,           /* (preview_lead + feedback_latency) att_rate_hz < 62 steps (the history kept) */
  DQ_ERR_COM_HOLD_TAU,         /* com_hold_tau > 0 (enable_com_hold) */
  /* a switch for a part this firmware build leaves out (firmware/CMakeLists.txt) */
  DQ_ERR_PAYLOAD_ESTIMATE_LEFT_OUT, /* enable_payload_estimate on, built with DQ_FW_PAYLOAD_ESTIMATE=OFF */
  DQ_ERR_COM_HOLD_LEFT_OUT,    /* enable_com_hold on, built with DQ_FW_COM_HOLD=OFF */
  DQ_ERR_COUNT
} dq_error_t;

/* "quad.mass: finite and > 0"-style description of a code (static string). */
const char* dq_fc_error_name(dq_error_t e);

typedef struct {
  float pos_W[3];    /* [m] */
  float vel_W[3];    /* [m/s] */
  float att[3];      /* roll, pitch, yaw (ZYX) [rad] */
  float rate_B[3];   /* gyro [rad/s] */
  float accel_B[3];  /* kinematic acceleration of the airframe in B (specific force + R^T g) [m/s^2] */
} dq_sensors_t;

typedef struct {
  float pos_W[3], vel_W[3], acc_W[3]; /* [m], [m/s], [m/s^2] */
  float yaw;                          /* [rad] */
  float att[3];                       /* direct attitude (enable_position = 0) [rad] */
  float thrust;                       /* direct thrust (enable_position = 0) [N] */
  float ee_target_W[3];               /* end-effector target (enable_ee_hold) [m] */
  float theta[3];                     /* joint setpoint [rad] */
} dq_setpoints_t;

/* What the arm feedforward reads beyond dq_sensors_t and dq_setpoints_t (dq_fc_step_arm). */
typedef struct {
  float theta_meas[3];   /* servo present positions as read over the bus [rad]; NaN: no reading */
  float theta_ahead[3];  /* joint reference servo_lead + preview_lead ahead [rad]; NaN: no preview */
  float torque_ff_B[3];  /* external feedforward torque added to the command (a ground station) [N m] */
  float force_ff_B[3];   /* external feedforward force on the airframe, into the position loop [N] */
  float tau_load[3];     /* servo present loads as read over the bus, +theta [N m]; NaN: none (payload estimate) */
} dq_arm_inputs_t;

typedef struct {
  float omega[4];       /* rotor speeds, rotors 1..4 (front-right, back-right, back-left, front-left) [rad/s] */
  float omega_norm[4];  /* omega / omega_max */
  float theta_cmd[3];   /* servo commands, the Delta's joints [rad] */
  uint8_t servo_tick;   /* 1 when theta_cmd was refreshed this step (send it on the bus) */
} dq_commands_t;

typedef struct {
  uint32_t flags;       /* dq::FcFlag bits (flight_controller.hpp) */
  uint8_t pos_tick, servo_tick;
  float torque_baseline_B[3], torque_ff_B[3], torque_l1_B[3], torque_cmd_B[3]; /* [N m] */
  float thrust_cmd;     /* [N] */
  float att_cmd[3];     /* [rad] */
  float l1_sigma[2];    /* matched estimates, roll, pitch [N m] */
  float ctf_arm_B[3];   /* the CTF's model arm reaction [N m] */
  float force_ff_B[3];  /* the arm's reaction force fed into the position loop (enable_force_ff) [N] */
  float payload_mass;   /* the payload estimate fed into the CTF (enable_payload_estimate) [kg] */
  float payload_offset_D[3]; /* its offset from the platform centre, D axes [m] */
  float theta_offset[3]; /* servo-feedback offset of the CTF's joint model [rad] */
} dq_telemetry_t;

/* The reference vehicle's parameters (core's reference_flight_controller_params)
 * with its L1 designs left zero: fill l1_design from the ground. */
void dq_fc_reference_params(dq_params_t* p);

/* Checks every parameter (first failure returned), then initialises. On an
 * error the controller is left uninitialised. */
dq_error_t dq_fc_init(const dq_params_t* p);

/* One attitude period. Outputs are always finite (idle when not initialised,
 * which returns DQ_ERR_NOT_INITIALISED). */
dq_error_t dq_fc_step(float dt, const dq_sensors_t* s, const dq_setpoints_t* sp, dq_commands_t* out);

/* The same with the arm feedforward's inputs (arm may be NULL: no present positions, no
 * preview, no external feedforward; dq_fc_step is this with NULL). */
dq_error_t dq_fc_step_arm(float dt, const dq_sensors_t* s, const dq_setpoints_t* sp, const dq_arm_inputs_t* arm,
                          dq_commands_t* out);

/* Telemetry of the last step (zeros before the first). */
void dq_fc_telemetry(dq_telemetry_t* t);

#ifdef __cplusplus
}
#endif

#endif /* DQ_FLIGHT_H */
