#include "semihosting.h"

enum { SYS_WRITE0 = 0x04, SYS_EXIT_EXTENDED = 0x20 };
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

static uint32_t sh_call(uint32_t op, const void* arg) {
  register uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void sh_puts(const char* s) { sh_call(SYS_WRITE0, s); }

void sh_put_u32(uint32_t v) {
  char b[12];
  int i = 11;
  b[i] = 0;
  do {
    b[--i] = (char)('0' + v % 10u);
    v /= 10u;
  } while (v && i > 0);
  sh_puts(b + i);
}

void sh_put_i32(int32_t v) {
  if (v < 0) {
    sh_puts("-");
    sh_put_u32((uint32_t)(-(v + 1)) + 1u);
  } else {
    sh_put_u32((uint32_t)v);
  }
}

void sh_put_hex(uint32_t v) {
  char b[11] = "0x";
  for (int i = 0; i < 8; ++i) {
    const uint32_t d = (v >> (28 - 4 * i)) & 0xFu;
    b[2 + i] = (char)(d < 10u ? '0' + d : 'a' + d - 10u);
  }
  b[10] = 0;
  sh_puts(b);
}

void sh_put_f32(float v) {
  if (v != v) {
    sh_puts("nan");
    return;
  }
  if (v < 0.0f) {
    sh_puts("-");
    v = -v;
  }
  if (v > 3.0e38f) {
    sh_puts("inf");
    return;
  }
  int e = 0;
  if (v != 0.0f) {
    while (v >= 10.0f) {
      v *= 0.1f;
      ++e;
    }
    while (v < 1.0f) {
      v *= 10.0f;
      --e;
    }
  }
  uint32_t m = (uint32_t)(v * 100000.0f + 0.5f); /* 6 significant digits */
  if (m >= 1000000u) {
    m /= 10u;
    ++e;
  }
  char b[10];
  b[0] = (char)('0' + m / 100000u);
  b[1] = '.';
  for (int i = 0; i < 5; ++i) {
    uint32_t p = 10000u;
    for (int k = 0; k < i; ++k) p /= 10u;
    b[2 + i] = (char)('0' + (m / p) % 10u);
  }
  b[7] = 'e';
  b[8] = 0;
  sh_puts(b);
  sh_put_i32(e);
}

void sh_exit(uint32_t code) {
  const uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, code};
  sh_call(SYS_EXIT_EXTENDED, block);
  for (;;) {
  }
}
