/* Stand-in: the deck pin the bus' driver enable is on. */
#pragma once
#include <stdint.h>
typedef struct { uint32_t id; } deckPin_t;
#define DECK_GPIO_IO1 ((deckPin_t){1})
