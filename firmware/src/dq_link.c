/* The processor-in-the-loop link's framing (dq_link.h): CRC-16/CCITT-FALSE and COBS. */
#include "dq_link.h"

uint16_t dq_link_crc16(const uint8_t* p, size_t n, uint16_t crc) {
  for (size_t i = 0; i < n; ++i) {
    crc ^= (uint16_t)((uint16_t)p[i] << 8);
    for (int b = 0; b < 8; ++b) crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
  }
  return crc;
}

size_t dq_link_cobs_encode(const uint8_t* in, size_t n, uint8_t* out, size_t cap) {
  size_t code_at = 0, o = 1;
  uint8_t code = 1;
  if (cap == 0) return 0;
  for (size_t i = 0; i < n; ++i) {
    if (in[i] != 0) {
      if (o >= cap) return 0;
      out[o++] = in[i];
      ++code;
    }
    if (in[i] == 0 || code == 0xFF) {
      out[code_at] = code;
      code = 1;
      code_at = o;
      if (o >= cap) return 0;
      ++o;
    }
  }
  out[code_at] = code;
  return o;
}

size_t dq_link_cobs_decode(const uint8_t* in, size_t n, uint8_t* out, size_t cap) {
  size_t i = 0, o = 0;
  while (i < n) {
    const uint8_t code = in[i++];
    if (code == 0 || i + code - 1u > n) return 0;
    for (uint8_t k = 1; k < code; ++k) {
      if (o >= cap) return 0;
      out[o++] = in[i++];
    }
    if (code != 0xFF && i < n) {
      if (o >= cap) return 0;
      out[o++] = 0;
    }
  }
  return o;
}
