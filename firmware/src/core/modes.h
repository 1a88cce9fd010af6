// The control modes. A mode is one file (mode_<name>.cpp: its entry, its constants from the settings, its control
// update, its reported setpoint and the commands that start it) and one descriptor, registered in modes.cpp by
// its proto::Mode number. channel.cpp runs the descriptors and knows no mode by name.
#pragma once
#include <stdint.h>

#include "channel_state.h"

namespace channel {

// What channel.cpp needs of a mode (kept in flash: mode() copies one out).
struct ModeOps {
  // On entering the mode (the controller's integrator and derivative are reset first).
  void (*enter)(State& s);
  // The mode's constants from the settings (outside the tick: on every set_mode and after a settings change).
  void (*configure)(State& s);
  // One control update from the filtered reading y; ticks: ticks since the channel's last update.
  void (*update)(State& s, uint16_t y, uint8_t ticks);
  // The active setpoint in Pa Q8 (0 in open-loop modes).
  int32_t (*setpoint_q8)(const State& s);
  // SET_MODE: whether channel ch may be switched to the mode (a proto::Status; nullptr: always OK) and how it is
  // (nullptr: set_mode).
  uint8_t (*selectable)(uint8_t ch);
  void (*select)(uint8_t ch);
  uint8_t flags;  // OPEN_LOOP, VENTED (channel_state.h)
};

// The descriptor of mode number m (a copy from flash).
ModeOps mode_of(uint8_t m);
// Number of registered modes (= the schema's Mode count).
extern const uint8_t MODE_COUNT;

// Descriptor pieces several modes share: nothing to do, no setpoint.
void no_op(State& s);
// No setpoint to report (open-loop modes).
int32_t no_setpoint(const State& s);

// The descriptors (one per mode file).
extern const ModeOps VENT_MODE, DUTY_MODE, BANGBANG_MODE, PID_MODE, TRAJECTORY_MODE, POT_DUTY_MODE;

}  // namespace channel
