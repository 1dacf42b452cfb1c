/* The processor-in-the-loop flight image: the flight controller's C interface
 * (dq_flight.h, the same dq_fc_init / dq_fc_step / dq_fc_telemetry the
 * Crazyflie app calls) driven over USART1 by the simulator (deltaquad.sim.mcu)
 * with the framed, checksummed protocol of dq_link.h.
 *
 * Under qemu-system-arm -M netduinoplus2 the first -serial (here a chardev
 * socket) is USART1. QEMU's STM32F2xx USART model transmits a byte on each DR
 * write and holds one received byte (RXNE) until DR is read (read here by the
 * RXNE interrupt into a ring buffer); it drops bytes
 * while UE and RE are off, hence the HELLO frame once they are on: the host
 * sends nothing before it. SysTick (processor clock, no interrupt) times each
 * step; under -icount shift=0 it advances with the instructions run.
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

static uint8_t tx_payload[DQ_LINK_MAX_PAYLOAD + 2];
static uint8_t tx_frame[DQ_LINK_MAX_FRAME];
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
  const size_t m = dq_link_cobs_encode(tx_payload, n, tx_frame, sizeof tx_frame);
  for (size_t i = 0; i < m; ++i) uart_put(tx_frame[i]);
  uart_put(0);
}

static void send_error(dq_link_error_t e) {
  const uint32_t w = (uint32_t)e;
  send(DQ_LINK_ERROR, &w, 1);
}

/* Receives one frame; returns the payload length (CRC removed) or 0 after reporting the error. */
static size_t receive(void) {
  size_t n = 0;
  int overflow = 0;
  for (;;) {
    const uint8_t b = uart_get();
    if (b == 0) break;
    if (n < sizeof rx_frame) rx_frame[n++] = b;
    else overflow = 1;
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

#define COMMAND_WORDS (3 + 4 + 4 + 3 + 1 + 1 + 12 + 1 + 3 + 2 + 3)

int main(void) {
  kSysTick[1] = 0x00FFFFFFu; /* LOAD */
  kSysTick[2] = 0;           /* VAL */
  kSysTick[0] = 0x5u;        /* processor clock, enabled, no interrupt */
  USART_BRR = 0x16Du;        /* 460800 baud at 168 MHz APB2 84 MHz (the model ignores it) */
  uart_irq_on();
  USART_CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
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
      if (n != 4 + 4 * (2 + 15 + 20)) {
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
      uint32_t w[COMMAND_WORDS];
      uint32_t* p = w;
      *p++ = seq;
      *p++ = (uint32_t)e;
      *p++ = elapsed(a, b);
      memcpy(p, c.omega, 16), p += 4;
      memcpy(p, c.omega_norm, 16), p += 4;
      memcpy(p, c.theta_cmd, 12), p += 3;
      *p++ = c.servo_tick;
      *p++ = t.flags;
      memcpy(p, t.torque_baseline_B, 12), p += 3;
      memcpy(p, t.torque_ff_B, 12), p += 3;
      memcpy(p, t.torque_l1_B, 12), p += 3;
      memcpy(p, t.torque_cmd_B, 12), p += 3;
      memcpy(p, &t.thrust_cmd, 4), p += 1;
      memcpy(p, t.att_cmd, 12), p += 3;
      memcpy(p, t.l1_sigma, 8), p += 2;
      memcpy(p, t.ctf_arm_B, 12), p += 3;
      send(DQ_LINK_COMMANDS, w, (size_t)(p - w));
    } else {
      send_error(DQ_LINK_BAD_TYPE);
    }
  }
}
