/* Stand-in (prototypes): the test records the pin's level. */
#pragma once
#include "deck_constants.h"
#define LOW 0x0
#define HIGH 0x1
#define OUTPUT 0x1
void pinMode(const deckPin_t pin, const uint32_t mode);
void digitalWrite(const deckPin_t pin, const uint32_t val);
