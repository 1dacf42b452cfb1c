/* The transports QEMU offers a processor-in-the-loop link, side by side
 * (benchmarks/pil_links.py): the image waits for a 0x00-terminated frame,
 * runs a loop of fixed length (the step's stand-in, ECHO_WORK turns of 2
 * instructions), answers with a 160-byte frame and its delimiter, again and
 * again; a one-byte frame "Q" ends it (semihosting exit, code 0). The
 * transport is chosen by the semihosting command line (QEMU's -append):
 *
 *   link=uart_poll  USART1, polling RXNE and TXE
 *   link=uart_irq   USART1, reception by the RXNE interrupt, WFI while empty
 *                   (firmware/pil/pil_main.c's USART link)
 *   link=console    the semihosting console (QEMU's -semihosting-config
 *                   chardev=): SYS_READC a byte, SYS_WRITE0 the reply
 *   (none)          SYS_READ / SYS_WRITE on ":tt", QEMU's standard input and
 *                   output (pil_main.c's semihost link)
 *
 * SysTick runs (no interrupt) as in the flight image: with -icount sleep=off
 * QEMU warps to the next timer while the CPU is halted.
 */
#include <stdint.h>
#include <string.h>

#include "semihosting.h"

#define ECHO_WORK 6000u
#define REPLY 160u

#define USART1_BASE 0x40011000u
#define USART_SR (*(volatile uint32_t*)(USART1_BASE + 0x00u))
#define USART_DR (*(volatile uint32_t*)(USART1_BASE + 0x04u))
#define USART_CR1 (*(volatile uint32_t*)(USART1_BASE + 0x0Cu))
#define SR_RXNE (1u << 5)
#define SR_TXE (1u << 7)
#define CR1_ON ((1u << 13) | (1u << 3) | (1u << 2)) /* UE, TE, RE */
#define CR1_RXNEIE (1u << 5)

enum { SYS_OPEN = 0x01, SYS_WRITEC = 0x03, SYS_WRITE0 = 0x04, SYS_WRITE = 0x05, SYS_READ = 0x06, SYS_READC = 0x07,
       SYS_GET_CMDLINE = 0x15 };
enum { UART_POLL, UART_IRQ, CONSOLE, TT };

__attribute__((noinline)) static void spin(uint32_t n) {
  __asm__ volatile("1: subs %0, %0, #1\n   bne 1b\n" : "+r"(n) : : "cc");
}

static uint32_t sh_op(uint32_t op, const void* arg) {
  register uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

static int mode;
static uint32_t tt_in, tt_out, tt_len, tt_pos;
static uint8_t tt_buf[2048];

#define RING 4096u
static volatile uint8_t ring[RING];
static volatile uint32_t ring_head, ring_tail;

static void usart1_isr(void) {
  while (USART_SR & SR_RXNE) {
    ring[ring_head % RING] = (uint8_t)(USART_DR & 0xFFu);
    ++ring_head;
  }
}

extern void (*const dq_vectors[16])(void);
static void (*vtab[16 + 82])(void) __attribute__((aligned(512)));

static uint8_t get(void) {
  switch (mode) {
    case UART_POLL:
      while (!(USART_SR & SR_RXNE)) {
      }
      return (uint8_t)(USART_DR & 0xFFu);
    case UART_IRQ:
      for (;;) {
        __asm__ volatile("cpsid i" ::: "memory");
        if (ring_tail != ring_head) break;
        __asm__ volatile("wfi\n cpsie i\n" ::: "memory");
      }
      __asm__ volatile("cpsie i" ::: "memory");
      return ring[ring_tail++ % RING];
    case CONSOLE:
      return (uint8_t)sh_op(SYS_READC, 0);
    default:
      while (tt_pos == tt_len) {
        const uint32_t a[3] = {tt_in, (uint32_t)(uintptr_t)tt_buf, sizeof tt_buf};
        const uint32_t left = sh_op(SYS_READ, a);
        if (left >= sizeof tt_buf) sh_exit(4);
        tt_len = sizeof tt_buf - left;
        tt_pos = 0;
      }
      return tt_buf[tt_pos++];
  }
}

static void put_frame(const uint8_t* p, uint32_t n) { /* n bytes without zeros, then the delimiter */
  if (mode == UART_POLL || mode == UART_IRQ) {
    for (uint32_t i = 0; i <= n; ++i) {
      while (!(USART_SR & SR_TXE)) {
      }
      USART_DR = p[i];
    }
  } else if (mode == CONSOLE) {
    sh_op(SYS_WRITE0, p); /* up to its terminating zero */
    const uint32_t z = 0;
    sh_op(SYS_WRITEC, &z);
  } else {
    const uint32_t a[3] = {tt_out, (uint32_t)(uintptr_t)p, n + 1u};
    if (sh_op(SYS_WRITE, a) != 0) sh_exit(4);
  }
}

static int cmdline_mode(void) {
  static char line[256];
  uint32_t a[2] = {(uint32_t)(uintptr_t)line, sizeof line};
  if (sh_op(SYS_GET_CMDLINE, a) != 0) return TT;
  const uint32_t n = a[1] < sizeof line ? a[1] : (uint32_t)sizeof line;
  static const struct {
    const char* key;
    int mode;
  } keys[] = {{"link=uart_poll", UART_POLL}, {"link=uart_irq", UART_IRQ}, {"link=console", CONSOLE}};
  for (unsigned k = 0; k < sizeof keys / sizeof keys[0]; ++k) {
    const size_t m = strlen(keys[k].key);
    for (uint32_t i = 0; i + m <= n; ++i)
      if (memcmp(line + i, keys[k].key, m) == 0) return keys[k].mode;
  }
  return TT;
}

int main(void) {
  volatile uint32_t* const systick = (volatile uint32_t*)0xE000E010u;
  systick[1] = 0x00FFFFFFu;
  systick[2] = 0;
  systick[0] = 0x5u;
  mode = cmdline_mode();
  if (mode == UART_IRQ) {
    for (unsigned i = 0; i < 16; ++i) vtab[i] = dq_vectors[i];
    for (unsigned i = 16; i < 16 + 82; ++i) vtab[i] = dq_vectors[11];
    vtab[16 + 37] = usart1_isr;
    *(volatile uint32_t*)0xE000ED08u = (uint32_t)(uintptr_t)vtab;
    __asm__ volatile("dsb\n isb" ::: "memory");
    *(volatile uint32_t*)0xE000E104u = 1u << (37u % 32u);
    USART_CR1 = CR1_ON | CR1_RXNEIE;
  } else if (mode == UART_POLL) {
    USART_CR1 = CR1_ON;
  } else if (mode == TT) {
    const uint32_t r[3] = {(uint32_t)(uintptr_t)":tt", 0, 3}, w[3] = {(uint32_t)(uintptr_t)":tt", 4, 3};
    tt_in = sh_op(SYS_OPEN, r);
    tt_out = sh_op(SYS_OPEN, w);
  }
  static uint8_t reply[REPLY + 1];
  for (uint32_t i = 0; i < REPLY; ++i) reply[i] = (uint8_t)(1u + i % 250u);
  reply[REPLY] = 0;
  static const uint8_t hello[2] = {'H', 0};
  put_frame(hello, 1);
  for (;;) {
    uint32_t n = 0;
    uint8_t first = 0, b;
    while ((b = get()) != 0) {
      if (n++ == 0) first = b;
    }
    if (n == 1 && first == 'Q') sh_exit(0);
    spin(ECHO_WORK);
    put_frame(reply, REPLY);
  }
}
