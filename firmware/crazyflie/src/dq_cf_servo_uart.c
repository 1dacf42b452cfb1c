/* The Delta's servo bus on the Crazyflie: Dynamixel Protocol 1.0 over half-duplex RS-485
 * on the deck's UART2 (pins TX2, RX2; the firmware's uart2 driver, src/drivers/interface/
 * uart2.h) through an RS-485 transceiver whose driver enable DE (with /RE tied to it, or a
 * receiver that stays on: the echo is recognised) is on deck pin IO1 (DQ_CF_SERVO_DE_PIN).
 *
 * dqCfServoBusSend is called by the controller (dq_cf_controller.c) on its servo ticks, in
 * the stabilizer task: it only hands the goal packet to this file's task through a one-deep
 * mailbox (xQueueOverwrite never blocks; a newer goal replaces one not yet on the wire), so
 * the 1 kHz loop never waits for the bus. The task, for each goal packet:
 *   1. the goal SYNC WRITE (broadcast: no reply): DE high, the packet by DMA
 *      (uart2SendDataDmaBlocking returns when the DMA has moved the last byte into the
 *      USART's data register), the USART's transmission-complete flag (TC: the last stop bit
 *      is out), DE low;
 *   2. the servos' present state, one READ per servo (the RX series has no bulk read;
 *      dq_servo_bus.h), each as:
 *      - the 8-byte READ written to the USART by polling, with the scheduler suspended
 *        (vTaskSuspendAll: interrupts stay on, no task runs): DE high, the bytes, TC, DE low.
 *        The bus is released a few us after the last stop bit whatever the stabilizer does,
 *        well inside the servos' return delay (20 us); the stabilizer waits at most the
 *        READ's 80 us for the CPU. (A DMA send would leave DE high until this task is
 *        scheduled again after the DMA's interrupt, which can be the stabilizer's whole
 *        step: the reply would collide with our own driver.)
 *      - the reply through the firmware's interrupt-driven reception (its RXNE interrupt
 *        fills a stream buffer): uart2GetDataWithTimeout for the bytes the driver still needs
 *        (dq_sb_reader_needed: never past the reply), at most one FreeRTOS tick at a time,
 *        fed to the driver's byte-wise receiver (resynchronisation, echo, checksum, id).
 *      - the timeout: derived by the driver from the baud rate, the servo's return delay and
 *        the reply's length (260 us at 1 Mbaud, 20 us, 12 bytes), measured on the firmware's
 *        microsecond timer (usecTimestamp: TIM7, 1 us resolution). The wait itself is in
 *        FreeRTOS ticks (configTICK_RATE_HZ 1000: 1 ms resolution), the only timeout the
 *        uart2 driver's reception offers: a missing reply is declared at the first tick
 *        after its deadline (0-1 ms late). A reply that arrives after its deadline but before
 *        that tick is taken and counted (lateReply).
 *   3. the readings go to the controller through a single-writer exchange
 *      (dq_sb_exchange_t: two slots and a sequence number, no lock); the controller takes
 *      them with dqCfServoBusLatest, NaN for a servo whose reading is older than
 *      dqbus.maxAgeUs (25 ms: one missed cycle is bridged, two are not).
 * At its start the task reads each servo's return delay time (control table 5) for its
 * timeout; a servo that does not answer, or whose status has the checksum or instruction
 * error bit, is given the factory default (250: 500 us); a register above the RX-24F's 254
 * is clamped to 508 us (read_return_delay).
 *
 * Bus budget (dq_sb_budget, docs/firmware.md) at DQ_CF_SERVO_BAUD = 1 Mbaud, 8N1 (10 us a
 * character), 20 us return delay and 20 us turnaround per packet: the goal SYNC WRITE of
 * three servos, 23 bytes, 250 us; three READs (8 bytes) and their statuses (12 bytes), 720 us;
 * 970 us of the 10 ms servo period at 100 Hz (9.7 %). With every reply missing, 4.33 ms
 * (each READ waits its 260 us timeout and up to the next 1 ms tick). Each cycle is timed
 * (cycleUs); a goal send that ran past twice its bytes' wire time plus 100 us counts as
 * late, as does a packet replaced in the mailbox before it was sent. */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "FreeRTOS.h"
#include "queue.h"
#include "task.h"

#include "config.h"
#include "deck_constants.h"
#include "deck_digital.h"
#include "log.h"
#include "param.h"
#include "static_mem.h"
#include "stm32fxxx.h"
#include "uart2.h"
#include "usec_time.h"

#include "dq_servo_bus.h"

#define DQ_CF_SERVO_BAUD 1000000u
#define DQ_CF_SERVO_DE_PIN DECK_GPIO_IO1
#define DQ_CF_SERVO_RETURN_DELAY_US 20.0f /* control table 5 = 10 (2 us a unit) */
#define DQ_CF_SERVO_FACTORY_DELAY_US 500.0f
/* RX-24F return delay register (control table 5): 2 us a unit, 0..254 */
#define DQ_CF_SERVO_US_PER_DELAY_UNIT 2.0f
#define DQ_CF_SERVO_MAX_DELAY_UNITS 254u
#define DQ_CF_SERVO_MAX_DELAY_US (DQ_CF_SERVO_US_PER_DELAY_UNIT * (float)DQ_CF_SERVO_MAX_DELAY_UNITS) /* 508 us */
/* below the stabilizer (STABILIZER_TASK_PRI): the bus waits for the control loop, never
 * the other way round */
#define DQ_CF_SERVO_TASK_PRI 3
#define DQ_CF_SERVO_STACK (2 * configMINIMAL_STACK_SIZE)

/* wire time of one 8N1 character [us] */
#define DQ_CF_CHAR_US (10.0f * 1e6f / (float)DQ_CF_SERVO_BAUD)

/* Calibration of the three servos (id, tick at theta = 0, direction), as dq_cf_controller.c's. */
extern const dq_sb_servo_t* dqCfServoCalibration(void);

typedef struct {
  uint32_t n;
  uint8_t data[DQ_SB_MAX_PACKET];
} dq_cf_packet_t;

STATIC_MEM_QUEUE_ALLOC(dqServoMailbox, 1, sizeof(dq_cf_packet_t));
STATIC_MEM_TASK_ALLOC(dqServoTask, DQ_CF_SERVO_STACK);

static QueueHandle_t g_mailbox;
static bool g_started;
static volatile uint32_t g_sent, g_late, g_replaced, g_late_replies, g_overruns;
static volatile uint32_t g_rdt_rejected, g_rdt_clamped; /* return delay reads refused, clamped */
static volatile uint16_t g_cycle_us;
static uint8_t g_read_enable = 1;
static uint32_t g_max_age_us = 25000u;

static dq_sb_reader_t g_reader;  /* the bus task's */
static dq_sb_exchange_t g_exchange; /* bus task -> controller */
static dq_sb_reading_t g_taken[3];  /* the controller's last consistent copy */
static uint8_t g_rx[DQ_SB_MAX_PACKET];

/* Waits for the USART's transmission-complete flag, at most timeout_us; false on timeout. */
static bool wait_tx_complete(uint32_t timeout_us) {
  const uint64_t t0 = usecTimestamp();
  while (USART_GetFlagStatus(UART2_TYPE, USART_FLAG_TC) == RESET) {
    if (usecTimestamp() - t0 > timeout_us) return false;
  }
  return true;
}

/* The goal packet by DMA, then the bus released; true when it kept its time budget. */
static bool send_goal(const dq_cf_packet_t* pkt) {
  const uint64_t t0 = usecTimestamp();
  digitalWrite(DQ_CF_SERVO_DE_PIN, HIGH);
  uart2SendDataDmaBlocking(pkt->n, (uint8_t*)pkt->data);
  const bool done = wait_tx_complete((uint32_t)(4.0f * DQ_CF_CHAR_US) + 1u);
  digitalWrite(DQ_CF_SERVO_DE_PIN, LOW);
  const float wire_us = (float)pkt->n * DQ_CF_CHAR_US;
  return done && (float)(usecTimestamp() - t0) <= 2.0f * wire_us + 100.0f;
}

/* A short packet written by polling with the scheduler suspended, the bus released right
 * after its last stop bit; returns that instant [us]. */
static uint32_t send_polled(const uint8_t* p, size_t n) {
  const uint32_t char_us = (uint32_t)DQ_CF_CHAR_US + 1u;
  vTaskSuspendAll();
  digitalWrite(DQ_CF_SERVO_DE_PIN, HIGH);
  for (size_t i = 0; i < n; ++i) {
    const uint64_t t0 = usecTimestamp();
    while (USART_GetFlagStatus(UART2_TYPE, USART_FLAG_TXE) == RESET && usecTimestamp() - t0 <= 4u * char_us) {
    }
    USART_SendData(UART2_TYPE, p[i]);
  }
  (void)wait_tx_complete(4u * char_us);
  digitalWrite(DQ_CF_SERVO_DE_PIN, LOW);
  const uint32_t t = (uint32_t)usecTimestamp();
  xTaskResumeAll();
  return t;
}

/* The bytes the receiver asks for, at most one FreeRTOS tick of waiting. */
static size_t receive_some(size_t want) {
  if (want > sizeof g_rx) want = sizeof g_rx;
  if (want == 0) want = 1;
  const int got = uart2GetDataWithTimeout(want, g_rx, 1);
  return got > 0 ? (size_t)got : 0u;
}

/* One servo's return delay time (control table 5, 2 us a unit) [us]:
 *   - the factory default when the servo does not answer, or answers a status with the
 *     checksum or the instruction error bit (it did not take the READ as sent, so its param
 *     is not the register; counted in rdtRejected), as the reader rejects such a reading;
 *   - a status with another error bit (voltage, angle limit, overheating, range, overload)
 *     still carries the register: taken;
 *   - the RX-24F's register holds 0..254 (0..508 us): a value above it is clamped to
 *     DQ_CF_SERVO_MAX_DELAY_US (counted in rdtClamped). */
static float read_return_delay(uint8_t id) {
  static dq_sb_txn_t t;
  if (dq_sb_txn_begin(&t, id, DQ_SB_ADDR_RETURN_DELAY, 1) != DQ_SB_OK) return DQ_CF_SERVO_FACTORY_DELAY_US;
  size_t n = 0;
  const uint8_t* p = dq_sb_txn_packet(&t, &n);
  /* a servo at the factory setting answers after 500 us */
  dq_sb_txn_sent(&t, send_polled(p, n), dq_sb_status_timeout_us(DQ_CF_SERVO_BAUD, 1, DQ_CF_SERVO_FACTORY_DELAY_US));
  dq_sb_status_t st = DQ_SB_PENDING;
  while (st == DQ_SB_PENDING) {
    const size_t got = receive_some(dq_sb_txn_needed(&t));
    if (got) st = dq_sb_txn_feed(&t, g_rx, got, NULL);
    if (st == DQ_SB_PENDING) st = dq_sb_txn_poll(&t, (uint32_t)usecTimestamp());
  }
  if (st != DQ_SB_OK && st != DQ_SB_SERVO_ERROR) return DQ_CF_SERVO_FACTORY_DELAY_US;
  if (t.error & DQ_SB_ERR_REJECTED) {
    ++g_rdt_rejected;
    return DQ_CF_SERVO_FACTORY_DELAY_US;
  }
  const uint8_t raw = dq_sb_txn_params(&t)[0];
  if (raw > DQ_CF_SERVO_MAX_DELAY_UNITS) {
    ++g_rdt_clamped;
    return DQ_CF_SERVO_MAX_DELAY_US;
  }
  return DQ_CF_SERVO_US_PER_DELAY_UNIT * (float)raw;
}

/* The present state of the three servos, each READ in turn, then published. */
static void read_cycle(void) {
  dq_sb_reader_start(&g_reader);
  size_t n = 0;
  const uint8_t* p;
  while ((p = dq_sb_reader_packet(&g_reader, &n)) != NULL) {
    dq_sb_reader_sent(&g_reader, send_polled(p, n));
    dq_sb_status_t st = DQ_SB_PENDING;
    while (st == DQ_SB_PENDING) {
      const size_t got = receive_some(dq_sb_reader_needed(&g_reader));
      const uint32_t now = (uint32_t)usecTimestamp();
      const bool late = (int32_t)(now - g_reader.txn.deadline_us) > 0;
      if (got) {
        st = dq_sb_reader_feed(&g_reader, g_rx, got, now);
        if (late && (st == DQ_SB_OK || st == DQ_SB_SERVO_ERROR)) ++g_late_replies;
      }
      if (st == DQ_SB_PENDING) st = dq_sb_reader_poll(&g_reader, now);
    }
  }
  dq_sb_exchange_publish(&g_exchange, g_reader.reading);
  /* a byte the RXNE interrupt did not take within its 10 us (USART overrun or line error) */
  if (uart2DidOverrun()) ++g_overruns;
}

static void dq_cf_servo_task(void* arg) {
  (void)arg;
  static dq_cf_packet_t pkt;
  for (int i = 0; i < 3; ++i) g_reader.return_delay_us[i] = read_return_delay(g_reader.servo[i].id);
  for (;;) {
    if (xQueueReceive(g_mailbox, &pkt, portMAX_DELAY) != pdTRUE) continue;
    const uint64_t t0 = usecTimestamp();
    if (!send_goal(&pkt)) ++g_late;
    ++g_sent;
    if (g_read_enable) read_cycle();
    const uint64_t dt = usecTimestamp() - t0;
    g_cycle_us = (uint16_t)(dt > 0xFFFFu ? 0xFFFFu : dt);
  }
}

/* Replaces the glue's weak no-op: starts the bus (UART2 at DQ_CF_SERVO_BAUD, DE low: the
 * transceiver listening), the reader with the servos' calibration, and the task, once. */
void dqCfServoBusInit(void) {
  if (g_started) return;
  if (dq_sb_reader_init(&g_reader, dqCfServoCalibration(), DQ_CF_SERVO_BAUD, DQ_CF_SERVO_RETURN_DELAY_US) !=
      DQ_SB_OK)
    return;
  pinMode(DQ_CF_SERVO_DE_PIN, OUTPUT);
  digitalWrite(DQ_CF_SERVO_DE_PIN, LOW);
  uart2Init(DQ_CF_SERVO_BAUD);
  g_mailbox = STATIC_MEM_QUEUE_CREATE(dqServoMailbox);
  STATIC_MEM_TASK_CREATE(dqServoTask, dq_cf_servo_task, "DQSERVO", NULL, DQ_CF_SERVO_TASK_PRI);
  g_started = true;
}

/* Replaces the glue's weak no-op: queues one packet for the bus task (never blocks).
 * A packet longer than the driver's DMA buffer (UART2_DMA_BUFFER_SIZE, 128 bytes; the goal
 * packet is 23) is refused and counted as late. */
void dqCfServoBusSend(const uint8_t* data, uint32_t n) {
  if (!g_started || n == 0) return;
  if (n > UART2_DMA_BUFFER_SIZE || n > DQ_SB_MAX_PACKET) {
    ++g_late;
    return;
  }
  static dq_cf_packet_t pkt;
  pkt.n = n;
  memcpy(pkt.data, data, n);
  if (uxQueueMessagesWaiting(g_mailbox) != 0) ++g_replaced;
  xQueueOverwrite(g_mailbox, &pkt);
}

/* Replaces the glue's weak one: the latest present positions [rad] and loads [N m] for the
 * controller (stabilizer task), NaN where a servo's reading is missing or older than
 * g_max_age_us. Keeps the last consistent copy when the exchange is being rewritten. */
void dqCfServoBusLatest(float theta[3], float torque[3]) {
  dq_sb_reading_t now[3];
  if (dq_sb_exchange_take(&g_exchange, now)) memcpy(g_taken, now, sizeof g_taken);
  dq_sb_fresh(g_taken, (uint32_t)usecTimestamp(), g_max_age_us, theta, torque);
}

/* Packets sent, sends that ran past their budget (or whose TC never came), packets
 * replaced by a newer one before they were sent. */
void dqCfServoBusStats(uint32_t* sent, uint32_t* late, uint32_t* replaced) {
  if (sent) *sent = g_sent;
  if (late) *late = g_late;
  if (replaced) *replaced = g_replaced;
}

/* The bus' counters (the reader's are written by the bus task only; a log read may see one
 * cycle's update half done, each 32-bit counter itself whole). */
LOG_GROUP_START(dqbus)
LOG_ADD(LOG_UINT32, sent, &g_sent)
LOG_ADD(LOG_UINT32, late, &g_late)
LOG_ADD(LOG_UINT32, replaced, &g_replaced)
LOG_ADD(LOG_UINT16, cycleUs, &g_cycle_us)
LOG_ADD(LOG_UINT32, reads, &g_reader.stats.reads)
LOG_ADD(LOG_UINT32, ok, &g_reader.stats.ok)
LOG_ADD(LOG_UINT32, timeouts, &g_reader.stats.timeouts)
LOG_ADD(LOG_UINT32, lateReply, &g_late_replies)
LOG_ADD(LOG_UINT32, overrun, &g_overruns)
LOG_ADD(LOG_UINT32, shortPkt, &g_reader.stats.short_packets)
LOG_ADD(LOG_UINT32, badCsum, &g_reader.stats.bad_checksums)
LOG_ADD(LOG_UINT32, badLen, &g_reader.stats.bad_lengths)
LOG_ADD(LOG_UINT32, wrongId, &g_reader.stats.wrong_ids)
LOG_ADD(LOG_UINT32, echoes, &g_reader.stats.echoes)
LOG_ADD(LOG_UINT32, noise, &g_reader.stats.noise_bytes)
LOG_ADD(LOG_UINT32, servoErr, &g_reader.stats.servo_errors)
LOG_ADD(LOG_UINT32, rejected, &g_reader.stats.rejected)
LOG_ADD(LOG_UINT8, errBits, &g_reader.stats.last_error)
LOG_ADD(LOG_UINT32, errVolt, &g_reader.stats.error_bit[0])
LOG_ADD(LOG_UINT32, errAngle, &g_reader.stats.error_bit[1])
LOG_ADD(LOG_UINT32, errHeat, &g_reader.stats.error_bit[2])
LOG_ADD(LOG_UINT32, errRange, &g_reader.stats.error_bit[3])
LOG_ADD(LOG_UINT32, errCsum, &g_reader.stats.error_bit[4])
LOG_ADD(LOG_UINT32, errLoad, &g_reader.stats.error_bit[5])
LOG_ADD(LOG_UINT32, errInst, &g_reader.stats.error_bit[6])
LOG_ADD(LOG_FLOAT, theta1, &g_reader.reading[0].theta)
LOG_ADD(LOG_FLOAT, theta2, &g_reader.reading[1].theta)
LOG_ADD(LOG_FLOAT, theta3, &g_reader.reading[2].theta)
LOG_ADD(LOG_FLOAT, load1, &g_reader.reading[0].torque)
LOG_ADD(LOG_FLOAT, load2, &g_reader.reading[1].torque)
LOG_ADD(LOG_FLOAT, load3, &g_reader.reading[2].torque)
LOG_ADD(LOG_FLOAT, rdt1, &g_reader.return_delay_us[0])
LOG_ADD(LOG_FLOAT, rdt2, &g_reader.return_delay_us[1])
LOG_ADD(LOG_FLOAT, rdt3, &g_reader.return_delay_us[2])
LOG_ADD(LOG_UINT32, rdtRejected, &g_rdt_rejected)
LOG_ADD(LOG_UINT32, rdtClamped, &g_rdt_clamped)
LOG_GROUP_STOP(dqbus)

/* read: 1 reads the servos' present state after each goal write (0: goals only);
 * maxAgeUs: the oldest reading the controller is given. */
PARAM_GROUP_START(dqbus)
PARAM_ADD(PARAM_UINT8, read, &g_read_enable)
PARAM_ADD(PARAM_UINT32, maxAgeUs, &g_max_age_us)
PARAM_GROUP_STOP(dqbus)
