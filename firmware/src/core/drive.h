// The coils of the channels for one tick: each controller output (or open-loop duty) onto its supply coil and,
// with 2/2 pairs, its exhaust coil. Runs every tick for every channel (the soft-PWM needs the 1 ms steps).
#pragma once
#include <stdint.h>

#include "channel_state.h"

namespace channel {

// One tick of coil d with the demanded energised fraction duty at position ph of its PWM period: the on-time
// latched at the period start, then the state machine.
__attribute__((always_inline)) inline bool step(valve::Driver& d, uint16_t duty, uint16_t ph) {
  if (ph == 0) d.latch(duty);
  return d.advance(duty, ph);
}

// Position in its PWM period of the channel before one at position ph: the periods of consecutive channels start
// stagger ticks apart (the last channel's first), so the channels' valves do not all open on the same tick (the
// supply and the coil power see the fills spread over the period) and no tick latches every on-time at once.
inline uint16_t phase_before(uint16_t ph) {
  const valve::Timing& t = valve::detail::t;
  return ph >= t.stagger ? (uint16_t)(ph - t.stagger) : (uint16_t)(ph + t.period - t.stagger);
}

// Steps the coil drivers of channel state s one tick at position ph of its PWM period (the exhaust one when
// pairs: exhaust valves fitted); returns the supply coil (bit 0), the exhaust coil (bit 1) and whether the
// channel wants supply air (bit 2).
__attribute__((always_inline)) inline uint8_t drive(State& s, bool pairs, uint16_t ph) {
  const uint8_t f = s.flags;
  const int16_t out = (f & VENTED) ? 0 : s.pid.out;
  uint8_t r = step(s.supply, out <= 0 ? 0 : (uint16_t)out, ph) ? 1 : 0;
  if (pairs) {
    uint16_t exhaust_duty = 0;  // energised fraction of the exhaust coil (energised = sealed)
    if (f & OPEN_LOOP) {
      exhaust_duty = s.supply.open() ? valve::DUTY_FULL : 0;  // open loop: the pair behaves like one 3/2 valve
    } else if (!(f & VENTED)) {
      exhaust_duty = (uint16_t)(valve::DUTY_FULL - (out < 0 ? (uint16_t)(-out) : 0));
    }
    if (step(s.exhaust, exhaust_duty, ph)) r |= 2;
  }
  if (s.supply.open() || out > 0) r |= 4;
  return r;
}

// The coils of channels st[0..n-1] (n >= 1) for one tick, the last channel first (at the shared phase, each
// channel before it stagger ticks behind): the supply coils (bit c for channel c), the exhaust coils << 8 and, in
// bit 16, whether any channel wants supply air.
inline uint32_t drive_all(State* st, uint8_t n, bool pairs) {
  uint8_t supply = 0, exhaust = 0, coils = 0;
  uint16_t ph = valve::detail::phase;
  for (State* p = st + n; p != st; ph = phase_before(ph)) {
    uint8_t r = drive(*--p, pairs, ph);
    supply = (uint8_t)((supply << 1) | (r & 1));
    exhaust = (uint8_t)((exhaust << 1) | ((r >> 1) & 1));
    coils |= r;
  }
  return supply | (uint32_t)exhaust << 8 | (coils & 4 ? 1UL << 16 : 0);
}

}  // namespace channel
