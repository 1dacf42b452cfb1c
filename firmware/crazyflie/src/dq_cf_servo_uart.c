/* The Delta's servo bus on the Crazyflie: Dynamixel Protocol 1.0 over half-duplex RS-485
 * on the deck's UART2 (pins TX2, RX2; the firmware's uart2 driver, src/drivers/interface/
 * uart2.h) through an RS-485 transceiver whose driver enable DE (with /RE tied to it) is
 * on deck pin IO1 (DQ_CF_SERVO_DE_PIN).
 *
 * dqCfServoBusSend is called by the controller (dq_cf_controller.c) on its servo ticks, in
 * the stabilizer task: it only hands the packet to this file's task through a one-deep
 * mailbox (xQueueOverwrite never blocks; a newer goal replaces one not yet on the wire), so
 * the 1 kHz loop never waits for the bus. The task, for each packet:
 *   1. drives DE high (the transceiver takes the bus),
 *   2. sends by DMA: uart2SendDataDmaBlocking returns when the DMA has moved the last byte
 *      into the USART's data register, i.e. up to two characters before the wire is idle,
 *   3. waits for the USART's transmission-complete flag (TC: the last stop bit is out),
 *      bounded by four character times,
 *   4. drops DE, releasing the bus before the servos' status replies (their return delay,
 *      20 us configured: the turn-around here is a few us),
 *   5. discards what the receiver took in meanwhile (nothing with /RE tied to DE; the echo
 *      of the packet with a transceiver whose receiver stays on).
 *
 * Bus budget (dq_sb_budget, docs/firmware.md): 8N1 at DQ_CF_SERVO_BAUD = 1 Mbaud is 10 us a
 * character; the goal SYNC WRITE of three servos is 23 bytes, 230 us of the 10 ms servo
 * period at 100 Hz (2.3 %). Each send is timed (usecTimestamp) against twice its bytes'
 * wire time plus 100 us of task latency; a late one counts as an overrun
 * (dqCfServoBusStats), as does a packet replaced in the mailbox before it was sent. */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "FreeRTOS.h"
#include "queue.h"
#include "task.h"

#include "config.h"
#include "deck_constants.h"
#include "deck_digital.h"
#include "static_mem.h"
#include "stm32fxxx.h"
#include "uart2.h"
#include "usec_time.h"

#include "dq_servo_bus.h"

#define DQ_CF_SERVO_BAUD 1000000u
#define DQ_CF_SERVO_DE_PIN DECK_GPIO_IO1
/* below the stabilizer (STABILIZER_TASK_PRI): the bus waits for the control loop, never
 * the other way round */
#define DQ_CF_SERVO_TASK_PRI 3
#define DQ_CF_SERVO_STACK (2 * configMINIMAL_STACK_SIZE)

/* wire time of one 8N1 character [us] */
#define DQ_CF_CHAR_US (10.0f * 1e6f / (float)DQ_CF_SERVO_BAUD)

typedef struct {
  uint32_t n;
  uint8_t data[DQ_SB_MAX_PACKET];
} dq_cf_packet_t;

STATIC_MEM_QUEUE_ALLOC(dqServoMailbox, 1, sizeof(dq_cf_packet_t));
STATIC_MEM_TASK_ALLOC(dqServoTask, DQ_CF_SERVO_STACK);

static QueueHandle_t g_mailbox;
static bool g_started;
static volatile uint32_t g_sent, g_late, g_replaced;

/* Waits for the USART's transmission-complete flag, at most timeout_us; false on timeout. */
static bool wait_tx_complete(uint32_t timeout_us) {
  const uint64_t t0 = usecTimestamp();
  while (USART_GetFlagStatus(UART2_TYPE, USART_FLAG_TC) == RESET) {
    if (usecTimestamp() - t0 > timeout_us) return false;
  }
  return true;
}

static void dq_cf_servo_task(void* arg) {
  (void)arg;
  static dq_cf_packet_t pkt;
  for (;;) {
    if (xQueueReceive(g_mailbox, &pkt, portMAX_DELAY) != pdTRUE) continue;
    const uint64_t t0 = usecTimestamp();
    digitalWrite(DQ_CF_SERVO_DE_PIN, HIGH);
    uart2SendDataDmaBlocking(pkt.n, pkt.data);
    const bool done = wait_tx_complete((uint32_t)(4.0f * DQ_CF_CHAR_US) + 1u);
    digitalWrite(DQ_CF_SERVO_DE_PIN, LOW);
    uint8_t c;
    while (uart2GetCharWithTimeout(&c, 0)) {
    }
    const float wire_us = (float)pkt.n * DQ_CF_CHAR_US;
    if (!done || (float)(usecTimestamp() - t0) > 2.0f * wire_us + 100.0f) ++g_late;
    ++g_sent;
  }
}

/* Replaces the glue's weak no-op: starts the bus (UART2 at DQ_CF_SERVO_BAUD, DE low: the
 * transceiver listening) and its task, once. */
void dqCfServoBusInit(void) {
  if (g_started) return;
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

/* Packets sent, sends that ran past their budget (or whose TC never came), packets
 * replaced by a newer one before they were sent. */
void dqCfServoBusStats(uint32_t* sent, uint32_t* late, uint32_t* replaced) {
  if (sent) *sent = g_sent;
  if (late) *late = g_late;
  if (replaced) *replaced = g_replaced;
}
