/* The processor-in-the-loop flight image: the flight controller's C interface
 * (dq_flight.h, the same dq_fc_init / dq_fc_step / dq_fc_telemetry the
 * Crazyflie app calls) driven by the simulator (deltaquad.sim.mcu) with the
 * framed, checksummed protocol of dq_link.h, over one of two links chosen by
 * the semihosting command line (QEMU's -append):
 *
 *   semihost (default): the frames move through ARM semihosting SYS_READ and
 *     SYS_WRITE on ":tt", which QEMU serves from its own standard input and
 *     output (the simulator's socket): a whole frame per call, the emulated
 *     CPU stopped inside the call while it waits (no instructions run, the
 *     virtual clock does not move).
 *   uart ("link=uart" on the command line): USART1, the first -serial of
 *     QEMU's netduinoplus2 (a chardev socket). QEMU's STM32F2xx USART model
 *     transmits a byte on each DR write and holds one received byte (RXNE)
 *     until DR is read (here by the RXNE interrupt into a ring buffer, WFI
 *     while it is empty); it drops bytes while UE and RE are off, hence the
 *     HELLO frame once they are on: the host sends nothing before it.
 *
 * SysTick (processor clock, no interrupt) times each step; under -icount
 * shift=0 it advances with the instructions run.
 */
#include <stdint.h>
#include <string.h>

#include "dq_flight.h"
#include "dq_link.h"
#include "semihosting.h"

#define USART1_BASE 0x40011000u
#define USART_SR (*(volatile uint32_t*)(USART1_BASE + 0x00u))
#define USART_DR (*(volatile uint32_t*)(USART1_BASE + 0x04u))
#define USART_BRR (*(volatile uint32_t*)(USART1_BASE + 0x08u))
#define USART_CR1 (*(volatile uint32_t*)(USART1_BASE + 0x0Cu))
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TXE (1u << 7)
#define USART_CR1_UE (1u << 13)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RE (1u << 2)
#define USART_CR1_RXNEIE (1u << 5)

static volatile uint32_t* const kSysTick = (volatile uint32_t*)0xE000E010u;
static uint32_t elapsed(uint32_t from, uint32_t to) { return (from - to) & 0x00FFFFFFu; }

/* A loop of known length (2 instructions a turn) for the tick-to-instruction ratio. */
__attribute__((noinline)) static void spin(uint32_t n) {
  __asm__ volatile("1: subs %0, %0, #1\n   bne 1b\n" : "+r"(n) : : "cc");
}

static void uart_put(uint8_t b) {
  while (!(USART_SR & USART_SR_TXE)) {
  }
  USART_DR = b;
}

/* Reception by interrupt into a ring buffer; the main loop sleeps (WFI) while it is
 * empty. Polling RXNE instead keeps the emulated CPU busy and QEMU then hands over
 * the received bytes far more slowly (one per main-loop turn of its I/O thread). */
#define RING 4096u
static volatile uint8_t ring[RING];
static volatile uint32_t ring_head, ring_tail;

static void usart1_isr(void) {
  while (USART_SR & USART_SR_RXNE) {
    ring[ring_head % RING] = (uint8_t)(USART_DR & 0xFFu);
    ++ring_head;
  }
}

static uint8_t uart_get(void) {
  for (;;) {
    __asm__ volatile("cpsid i" ::: "memory");
    if (ring_tail != ring_head) break;
    __asm__ volatile("wfi\n cpsie i\n" ::: "memory"); /* wakes on the pending interrupt */
  }
  __asm__ volatile("cpsie i" ::: "memory");
  const uint8_t b = ring[ring_tail % RING];
  ++ring_tail;
  return b;
}

/* The vector table moved to RAM (VTOR) with the USART1 interrupt (IRQ 37) added. */
#define USART1_IRQ 37u
extern void (*const dq_vectors[16])(void);
static void (*vtab[16 + 82])(void) __attribute__((aligned(512)));

static void uart_irq_on(void) {
  for (unsigned i = 0; i < 16; ++i) vtab[i] = dq_vectors[i];
  for (unsigned i = 16; i < 16 + 82; ++i) vtab[i] = dq_vectors[11]; /* Default_Handler */
  vtab[16 + USART1_IRQ] = usart1_isr;
  *(volatile uint32_t*)0xE000ED08u = (uint32_t)(uintptr_t)vtab; /* SCB->VTOR */
  __asm__ volatile("dsb\n isb" ::: "memory");
  *(volatile uint32_t*)(0xE000E100u + 4u * (USART1_IRQ / 32u)) = 1u << (USART1_IRQ % 32u); /* NVIC ISER */
}

/* ARM semihosting calls of the semihost link (the operation in r0, its argument block in r1). */
enum { SYS_OPEN = 0x01, SYS_WRITE = 0x05, SYS_READ = 0x06, SYS_GET_CMDLINE = 0x15 };

static uint32_t sh_op(uint32_t op, const void* arg) {
  register uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

static uint32_t sh_in, sh_out;               /* ":tt" opened for reading and for writing */
static uint8_t sh_buf[DQ_LINK_MAX_FRAME];    /* bytes read and not yet used */
static uint32_t sh_len, sh_pos;

static uint32_t sh_open_tt(uint32_t mode) {
  const uint32_t a[3] = {(uint32_t)(uintptr_t)":tt", mode, 3};
  return sh_op(SYS_OPEN, a);
}

/* Refills sh_buf by one SYS_READ (whatever has arrived, at least a byte). */
static void sh_fill(void) {
  const uint32_t a[3] = {sh_in, (uint32_t)(uintptr_t)sh_buf, sizeof sh_buf};
  const uint32_t left = sh_op(SYS_READ, a); /* the count NOT read; all of it: end of file */
  if (left >= sizeof sh_buf) sh_exit(4);     /* the simulator closed its side */
  sh_len = sizeof sh_buf - left;
  sh_pos = 0;
}

static int use_uart;

/* "link=uart" in the semihosting command line (the image's name, then QEMU's -append). */
static int cmdline_asks_uart(void) {
  static char line[256];
  uint32_t a[2] = {(uint32_t)(uintptr_t)line, sizeof line};
  if (sh_op(SYS_GET_CMDLINE, a) != 0) return 0;
  static const char key[] = "link=uart";
  const uint32_t n = a[1] < sizeof line ? a[1] : (uint32_t)sizeof line; /* its length */
  for (uint32_t i = 0; i + (sizeof key - 1) <= n; ++i)
    if (memcmp(line + i, key, sizeof key - 1) == 0) return 1;
  return 0;
}

static void link_open(void) {
  use_uart = cmdline_asks_uart();
  if (use_uart) {
    USART_BRR = 0x16Du; /* 460800 baud at 168 MHz APB2 84 MHz (the model ignores it) */
    uart_irq_on();
    USART_CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
  } else {
    sh_in = sh_open_tt(0);  /* "r": QEMU's standard input */
    sh_out = sh_open_tt(4); /* "w": its standard output */
  }
}

static void link_write(const uint8_t* p, size_t n) {
  if (use_uart) {
    for (size_t i = 0; i < n; ++i) uart_put(p[i]);
  } else {
    const uint32_t a[3] = {sh_out, (uint32_t)(uintptr_t)p, (uint32_t)n};
    if (sh_op(SYS_WRITE, a) != 0) sh_exit(4); /* the simulator is gone */
  }
}

static uint8_t tx_payload[DQ_LINK_MAX_PAYLOAD + 2];
static uint8_t tx_frame[DQ_LINK_MAX_FRAME + 1];
static uint8_t rx_frame[DQ_LINK_MAX_FRAME];
static uint8_t rx_payload[DQ_LINK_MAX_PAYLOAD + 2];

static void send(uint8_t type, const uint32_t* words, size_t n_words) {
  tx_payload[0] = type;
  tx_payload[1] = tx_payload[2] = tx_payload[3] = 0;
  memcpy(tx_payload + 4, words, 4 * n_words);
  size_t n = 4 + 4 * n_words;
  const uint16_t crc = dq_link_crc16(tx_payload, n, 0xFFFFu);
  tx_payload[n++] = (uint8_t)(crc & 0xFFu);
  tx_payload[n++] = (uint8_t)(crc >> 8);
  const size_t m = dq_link_cobs_encode(tx_payload, n, tx_frame, sizeof tx_frame - 1);
  tx_frame[m] = 0;
  link_write(tx_frame, m + 1);
}

static void send_error(dq_link_error_t e) {
  const uint32_t w = (uint32_t)e;
  send(DQ_LINK_ERROR, &w, 1);
}

/* Receives one frame; returns the payload length (CRC removed) or 0 after reporting the error.
 * The semihost link takes the bytes up to the delimiter out of its buffer a run at a time. */
static size_t receive(void) {
  size_t n = 0;
  int overflow = 0;
  if (use_uart) {
    for (;;) {
      const uint8_t b = uart_get();
      if (b == 0) break;
      if (n < sizeof rx_frame) rx_frame[n++] = b;
      else overflow = 1;
    }
  } else {
    for (;;) {
      if (sh_pos == sh_len) sh_fill();
      const uint8_t* p = sh_buf + sh_pos;
      const uint8_t* z = memchr(p, 0, sh_len - sh_pos);
      const size_t take = z ? (size_t)(z - p) : sh_len - sh_pos;
      if (n + take <= sizeof rx_frame) {
        memcpy(rx_frame + n, p, take);
        n += take;
      } else {
        overflow = 1;
      }
      sh_pos += (uint32_t)take + (z ? 1u : 0u);
      if (z) break;
    }
  }
  if (overflow) {
    send_error(DQ_LINK_OVERFLOW);
    return 0;
  }
  const size_t m = dq_link_cobs_decode(rx_frame, n, rx_payload, sizeof rx_payload);
  if (m == 0) {
    send_error(DQ_LINK_BAD_COBS);
    return 0;
  }
  if (m < 6) {
    send_error(DQ_LINK_BAD_LENGTH);
    return 0;
  }
  const uint16_t crc = (uint16_t)(rx_payload[m - 2] | (rx_payload[m - 1] << 8));
  if (dq_link_crc16(rx_payload, m - 2, 0xFFFFu) != crc) {
    send_error(DQ_LINK_BAD_CRC);
    return 0;
  }
  return m - 2;
}

int main(void) {
  kSysTick[1] = 0x00FFFFFFu; /* LOAD */
  kSysTick[2] = 0;           /* VAL */
  kSysTick[0] = 0x5u;        /* processor clock, enabled, no interrupt */
  link_open();
  const uint32_t hello[2] = {DQ_LINK_VERSION, (uint32_t)sizeof(dq_params_t)};
  send(DQ_LINK_HELLO, hello, 2);

  static dq_params_t params;
  int initialised = 0;
  for (;;) {
    const size_t n = receive();
    if (n == 0) continue;
    const uint8_t type = rx_payload[0];
    if (type == DQ_LINK_QUIT) {
      sh_exit(0);
    } else if (type == DQ_LINK_PARAMS) {
      if (n != 4 + sizeof(dq_params_t)) {
        send_error(DQ_LINK_BAD_LENGTH);
        continue;
      }
      memcpy(&params, rx_payload + 4, sizeof params);
      const dq_error_t e = dq_fc_init(&params);
      initialised = e == DQ_OK;
      const uint32_t t0 = kSysTick[2];
      spin(100000);
      const uint32_t t1 = kSysTick[2];
      const uint32_t reply[2] = {(uint32_t)e, elapsed(t0, t1)};
      send(DQ_LINK_INIT_REPLY, reply, 2);
    } else if (type == DQ_LINK_STEP) {
      if (n != 4 + 8 + sizeof(dq_sensors_t) + sizeof(dq_setpoints_t)) {
        send_error(DQ_LINK_BAD_LENGTH);
        continue;
      }
      if (!initialised) {
        send_error(DQ_LINK_NOT_INITIALISED);
        continue;
      }
      uint32_t seq;
      float dt;
      dq_sensors_t s;
      dq_setpoints_t sp;
      memcpy(&seq, rx_payload + 4, 4);
      memcpy(&dt, rx_payload + 8, 4);
      memcpy(&s, rx_payload + 12, sizeof s);
      memcpy(&sp, rx_payload + 12 + sizeof s, sizeof sp);
      dq_commands_t c;
      const uint32_t a = kSysTick[2];
      const dq_error_t e = dq_fc_step(dt, &s, &sp, &c);
      const uint32_t b = kSysTick[2];
      dq_telemetry_t t;
      dq_fc_telemetry(&t);
      uint32_t w[DQ_LINK_COMMAND_WORDS];
      dq_link_pack_commands(seq, (uint32_t)e, elapsed(a, b), &c, &t, w);
      send(DQ_LINK_COMMANDS, w, DQ_LINK_COMMAND_WORDS);
    } else {
      send_error(DQ_LINK_BAD_TYPE);
    }
  }
}
