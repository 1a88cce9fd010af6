// Compile-time configuration of the softgrip firmware (override with -D on the compiler line).
#pragma once
#include <stdint.h>

#ifndef SG_CHANNELS
#define SG_CHANNELS 4
#endif
#if SG_CHANNELS < 1 || SG_CHANNELS > 8
#error "SG_CHANNELS must be 1..8"
#endif

// Ticks between two control updates of a channel (cfg::CONTROL_TICKS; 1 runs every channel's control every tick).
#ifndef SG_CONTROL_TICKS
#define SG_CONTROL_TICKS 4
#endif

#ifndef SG_BAUD
#define SG_BAUD 250000UL
#endif

// Git hash (first 8 hex digits) baked in by the build: -DSG_GIT_HASH=0x$(git rev-parse --short=8 HEAD).
#ifndef SG_GIT_HASH
#define SG_GIT_HASH 0x00000000UL
#endif

// UART ring sizes (bytes). The AVR layer and the native shim size their queues with these. TX: two 47-byte
// telemetry frames (4 channels) -- the main loop queues one every 2 ms at 500 Hz and the line drains 50 bytes in
// that time; RX: a longest command frame (16-byte payload, 22 bytes on the wire) plus a tick's worth of bytes.
#ifndef SG_UART_RX_SIZE
#define SG_UART_RX_SIZE 48
#endif
#ifndef SG_UART_TX_SIZE
#define SG_UART_TX_SIZE 96
#endif

namespace cfg {
constexpr uint8_t CHANNELS = SG_CHANNELS;
constexpr uint8_t FW_MAJOR = 0;
constexpr uint8_t FW_MINOR = 2;
constexpr uint8_t FW_PATCH = 0;
constexpr uint32_t GIT_HASH = SG_GIT_HASH;
constexpr uint32_t BAUD = SG_BAUD;
constexpr uint16_t UART_RX_SIZE = SG_UART_RX_SIZE;
constexpr uint16_t UART_TX_SIZE = SG_UART_TX_SIZE;
constexpr uint16_t TICK_HZ = 1000;            // tick rate (sensing, safety, coil drive); 1 tick = 1 ms
// Ticks between two control updates of a channel: the channels take turns, channel c on the ticks whose number is
// c modulo CONTROL_TICKS (one channel a tick with 4 channels). 4 ms is the shortest pulse the valves act on
// (min_pulse: VQ110U ~3.5 ms to open), and the on-time is latched once per PWM period anyway.
constexpr uint8_t CONTROL_TICKS = SG_CONTROL_TICKS;
static_assert(CONTROL_TICKS >= 1 && (CONTROL_TICKS & (CONTROL_TICKS - 1)) == 0,
              "a power of two: the turns follow the tick number's low byte across its wrap");
constexpr uint16_t CONTROL_HZ = TICK_HZ / CONTROL_TICKS;
constexpr uint8_t SENSOR_PERSIST = 20;        // ticks a reading must sit at a rail before it is a fault
constexpr uint8_t ESTOP_PERSIST = 2;          // ticks the e-stop input must read pressed
constexpr uint8_t SETTLE_TICKS = 20;          // sensor checks start after this many ticks from boot
}  // namespace cfg
