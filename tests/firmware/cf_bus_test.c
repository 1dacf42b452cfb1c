/* Host test of the Crazyflie servo bus task (firmware/crazyflie/src/dq_cf_servo_uart.c,
 * included here to reach its statics) against stand-ins of the firmware's headers
 * (tests/firmware/cf_bus_standin) implemented on a simulated clock: a USART whose bytes take
 * 10 us each (1 Mbaud), the driver enable pin, the uart2 driver's reception with its
 * FreeRTOS-tick timeout (1 ms ticks), and three simulated RX-24F that answer a READ after
 * their return delay while the driver enable is low. The task runs its real loop; the mailbox
 * hands it one goal packet per 10 ms and ends the run after the scenario's cycles.
 * Prints key=value lines; tests/python/test_crazyflie_bus.py checks them. */
#include <setjmp.h>
#include <stdio.h>

#include "dq_cf_servo_uart.c"

/* ---- simulated clock, USART, pin ---- */
USART_TypeDef fake_usart2;
static uint64_t now_us;
static int de_high;
static uint8_t tx[256];
static size_t tx_n;
static uint64_t tx_end_us;
static int echo_on;
static struct {
  uint8_t b;
  uint64_t at;
} rx[4096];
static size_t rx_n, rx_at;
static int collisions, suspended, max_suspend_depth;

/* ---- simulated servos ---- */
typedef struct {
  int alive;
  uint8_t table[50];      /* control table: 5 return delay, 36.. present position, speed, load */
  float actual_delay_us;  /* when it answers (its table's delay unless set) */
  uint8_t error;          /* the error byte of its first error_replies statuses (then 0) */
  int error_replies;
} servo_sim_t;
static servo_sim_t servo_sim[3];
static const dq_sb_servo_t CAL[3] = {{1, 512.0f, 1}, {2, 480.0f, -1}, {3, 530.0f, 1}};

const dq_sb_servo_t* dqCfServoCalibration(void) { return CAL; }

uint64_t usecTimestamp(void) { return now_us; }

static void rx_push(uint8_t b, uint64_t at) {
  if (rx_n < sizeof rx / sizeof rx[0]) {
    rx[rx_n].b = b;
    rx[rx_n].at = at;
    ++rx_n;
  }
}

static void wire(uint8_t b) {
  now_us += 10;
  tx_end_us = now_us;
  if (tx_n < sizeof tx) tx[tx_n++] = b;
  if (echo_on) rx_push(b, now_us);
}

/* A READ on the wire while the bus is released: the addressed servo answers. */
static void servos_hear(void) {
  if (tx_n != 8 || tx[0] != 0xFF || tx[1] != 0xFF || tx[4] != DQ_SB_INST_READ) return;
  for (int i = 0; i < 3; ++i) {
    if (CAL[i].id != tx[2] || !servo_sim[i].alive) continue;
    servo_sim_t* s = &servo_sim[i];
    uint8_t pkt[64];
    const uint8_t addr = tx[5], len = tx[6];
    pkt[0] = pkt[1] = 0xFF;
    pkt[2] = tx[2];
    pkt[3] = (uint8_t)(len + 2);
    pkt[4] = s->error_replies > 0 ? s->error : 0;
    if (s->error_replies > 0) --s->error_replies;
    memcpy(pkt + 5, s->table + addr, len);
    pkt[5 + len] = dq_sb_checksum(pkt + 2, (size_t)len + 3u);
    const float delay = s->actual_delay_us > 0.0f ? s->actual_delay_us : 2.0f * (float)s->table[5];
    const uint64_t start = tx_end_us + (uint64_t)delay;
    if (de_high || now_us > start) ++collisions; /* our driver still on the bus */
    for (size_t k = 0; k < (size_t)len + 6u; ++k) rx_push(pkt[k], start + 10u * (k + 1u));
  }
}

void pinMode(const deckPin_t pin, const uint32_t mode) {
  (void)pin;
  (void)mode;
}

void digitalWrite(const deckPin_t pin, const uint32_t val) {
  (void)pin;
  if (val == HIGH && !de_high) tx_n = 0;
  const int was = de_high;
  de_high = val == HIGH;
  if (was && !de_high) servos_hear();
}

FlagStatus USART_GetFlagStatus(USART_TypeDef* u, uint16_t flag) {
  (void)u;
  (void)flag;
  return SET; /* the simulated USART is done with each byte when USART_SendData returns */
}

void USART_SendData(USART_TypeDef* u, uint16_t data) {
  (void)u;
  wire((uint8_t)data);
}

void uart2Init(const uint32_t baudrate) { (void)baudrate; }

void uart2SendDataDmaBlocking(uint32_t size, uint8_t* data) {
  for (uint32_t i = 0; i < size; ++i) wire(data[i]);
}

/* As the firmware's: up to size bytes, waiting at most until the timeoutTicks-th tick
 * boundary from now (1 ms ticks). */
int uart2GetDataWithTimeout(size_t size, uint8_t* buffer, const uint32_t timeoutTicks) {
  const uint64_t deadline = (now_us / 1000u + timeoutTicks) * 1000u;
  size_t got = 0;
  while (got < size && rx_at < rx_n && rx[rx_at].at <= deadline) {
    if (rx[rx_at].at > now_us) now_us = rx[rx_at].at;
    buffer[got++] = rx[rx_at++].b;
  }
  if (got < size) now_us = deadline > now_us ? deadline : now_us;
  return (int)got;
}

bool uart2DidOverrun(void) { return false; }

void vTaskSuspendAll(void) {
  ++suspended;
  if (suspended > max_suspend_depth) max_suspend_depth = suspended;
}

BaseType_t xTaskResumeAll(void) {
  --suspended;
  return pdFALSE;
}

/* ---- the mailbox: one goal packet per 10 ms cycle, then the run ends ---- */
static jmp_buf done;
static int cycles_left;
static void (*task_fn)(void*);
static uint64_t cycle_start[16];
static uint64_t cycle_len_max;
static int cycle_k;

QueueHandle_t fake_queue_create(void) { return (QueueHandle_t)&cycles_left; }

void fake_task_create(void (*fn)(void*), const char* name, int priority) {
  (void)name;
  (void)priority;
  task_fn = fn;
}

BaseType_t xQueueReceive(QueueHandle_t q, void* item, TickType_t wait) {
  (void)q;
  (void)wait;
  if (cycle_k > 0) {
    const uint64_t len = now_us - cycle_start[cycle_k - 1];
    if (len > cycle_len_max) cycle_len_max = len;
  }
  if (cycles_left-- <= 0) longjmp(done, 1);
  now_us = (now_us / 10000u + 1u) * 10000u; /* the next servo tick */
  cycle_start[cycle_k++ % 16] = now_us;
  const float theta[3] = {0.1f, 0.2f, 0.3f}, rate[3] = {13.2f, 13.2f, 13.2f};
  dq_cf_packet_t* p = (dq_cf_packet_t*)item;
  size_t n = 0;
  dq_sb_goal_packet(CAL, theta, rate, p->data, sizeof p->data, &n, NULL);
  p->n = (uint32_t)n;
  return pdTRUE;
}

BaseType_t xQueueOverwrite(QueueHandle_t q, const void* item) {
  (void)q;
  (void)item;
  return pdTRUE;
}

UBaseType_t uxQueueMessagesWaiting(QueueHandle_t q) {
  (void)q;
  return 0;
}

/* ---- scenarios ---- */
static void set_servo(int i, int alive, uint8_t rdt, uint16_t pos, uint16_t load) {
  servo_sim_t* s = &servo_sim[i];
  memset(s, 0, sizeof *s);
  s->alive = alive;
  s->table[5] = rdt;
  s->table[36] = (uint8_t)(pos & 0xFF);
  s->table[37] = (uint8_t)(pos >> 8);
  s->table[40] = (uint8_t)(load & 0xFF);
  s->table[41] = (uint8_t)(load >> 8);
}

static void run(const char* name, int cycles) {
  /* the bus' state afresh */
  memset(&g_reader, 0, sizeof g_reader);
  memset(&g_exchange, 0, sizeof g_exchange);
  memset(g_taken, 0, sizeof g_taken);
  g_started = false;
  g_late_replies = g_sent = g_late = 0;
  g_rdt_rejected = g_rdt_clamped = 0;
  now_us = 0;
  rx_n = rx_at = 0;
  collisions = suspended = max_suspend_depth = 0;
  cycle_len_max = 0;
  cycle_k = 0;
  cycles_left = cycles;
  dqCfServoBusInit();
  if (setjmp(done) == 0) task_fn(NULL);
  const dq_sb_stats_t* s = &g_reader.stats;
  printf("%s.sent=%u\n", name, (unsigned)g_sent);
  printf("%s.reads=%u\n%s.ok=%u\n%s.timeouts=%u\n", name, (unsigned)s->reads, name, (unsigned)s->ok, name,
         (unsigned)s->timeouts);
  printf("%s.echoes=%u\n%s.noise=%u\n%s.late_replies=%u\n", name, (unsigned)s->echoes, name,
         (unsigned)s->noise_bytes, name, (unsigned)g_late_replies);
  printf("%s.collisions=%d\n%s.de_high_after=%d\n%s.suspend_depth=%d\n%s.suspended_after=%d\n", name, collisions,
         name, de_high, name, max_suspend_depth, name, suspended);
  printf("%s.cycle_max_us=%u\n%s.cycle_us=%u\n", name, (unsigned)cycle_len_max, name, (unsigned)g_cycle_us);
  for (int i = 0; i < 3; ++i) printf("%s.rdt%d=%g\n", name, i + 1, (double)g_reader.return_delay_us[i]);
  printf("%s.rdt_rejected=%u\n%s.rdt_clamped=%u\n", name, (unsigned)g_rdt_rejected, name, (unsigned)g_rdt_clamped);
  printf("%s.rejected=%u\n%s.servo_errors=%u\n", name, (unsigned)s->rejected, name, (unsigned)s->servo_errors);
  float th[3], tq[3];
  dqCfServoBusLatest(th, tq);
  for (int i = 0; i < 3; ++i) printf("%s.theta%d=%.9g\n%s.torque%d=%.9g\n", name, i + 1, (double)th[i], name, i + 1,
                                     (double)tq[i]);
  now_us += 30000; /* 30 ms later, no cycle: every reading too old */
  dqCfServoBusLatest(th, tq);
  printf("%s.stale_nan=%d\n", name, isnan(th[0]) && isnan(th[1]) && isnan(th[2]));
}

int main(void) {
  /* all three answer; servo 3 is set to a 200 us return delay, which the task reads at start */
  set_servo(0, 1, 10, 612, 512);
  set_servo(1, 1, 10, 400, 1024 + 256);
  set_servo(2, 1, 100, 530, 1023);
  run("all", 3);
  /* servo 2 silent */
  set_servo(1, 0, 10, 400, 0);
  run("silent2", 3);
  /* a transceiver whose receiver stays on: every packet comes back as its echo */
  set_servo(1, 1, 10, 400, 1024 + 256);
  echo_on = 1;
  run("echo", 3);
  echo_on = 0;
  /* servo 1 answers after 400 us while its table says 20 us: past the 260 us timeout, before
   * the next tick */
  set_servo(0, 1, 10, 612, 512);
  servo_sim[0].actual_delay_us = 400.0f;
  run("late1", 2);
  servo_sim[0].actual_delay_us = 0.0f;
  /* the return delay reads' statuses: servo 1's with the instruction bit (it did not take the
   * READ: refused, the factory default), servo 2's with the overheating bit (the register is
   * read all the same), servo 3's register at 255, above the RX-24F's 0..254 (clamped) */
  set_servo(0, 1, 10, 612, 512);
  servo_sim[0].error = DQ_SB_ERR_INSTRUCTION;
  servo_sim[0].error_replies = 1;
  set_servo(1, 1, 100, 400, 1024 + 256);
  servo_sim[1].error = DQ_SB_ERR_OVERHEATING;
  servo_sim[1].error_replies = 1;
  set_servo(2, 1, 255, 530, 1023);
  run("rdterr", 2);
  /* the checksum bit is refused as the instruction bit is */
  set_servo(0, 1, 10, 612, 512);
  servo_sim[0].error = DQ_SB_ERR_CHECKSUM;
  servo_sim[0].error_replies = 1;
  set_servo(1, 1, 10, 400, 1024 + 256);
  set_servo(2, 1, 254, 530, 1023);
  run("rdtcsum", 2);
  return 0;
}
