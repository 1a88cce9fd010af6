// Persistent settings: RAM copy of every value, range-checked writes, defaults from the generated flash table,
// and two EEPROM slots, each an image [magic][version][count][channels][generation u16][values f32...][crc16 LE]
// written a byte at a time. A save writes the next generation into the other slot; boot loads the newest valid.
#pragma once
#include <stdint.h>

#include "config.h"
#include "generated/protocol.h"

namespace settings {

constexpr uint8_t IMAGE_MAGIC = 0xA5;
constexpr uint16_t EEPROM_BASE = 0;
constexpr uint16_t SLOT_BYTES = 1024;  // slot k starts at EEPROM_BASE + k * SLOT_BYTES
// Ticks between two EEPROM byte writes (an ATmega2560 EEPROM write takes 3.4 ms; waiting 4 ms never blocks).
constexpr uint8_t WRITE_SPACING = 4;

// RAM slots: the schema's per-channel settings once per channel, the global ones once (counts generated).
constexpr uint8_t PER_CHANNEL = proto::SETTING_PER_CHANNEL_COUNT;
constexpr uint8_t GLOBAL = proto::SETTING_GLOBAL_COUNT;
constexpr uint8_t MAX_SLOTS = PER_CHANNEL * cfg::CHANNELS + GLOBAL;
// Number of RAM slots in use (MAX_SLOTS; 0 when the schema's per-channel settings are not ids 0..PER_CHANNEL-1).
uint8_t slots();

// Fills the slot map and loads the defaults (no storage access).
void init();
// Loads the newest valid slot (magic, version, size, generation parity, CRC, every value in range); with
// neither valid loads defaults and returns false.
bool load();
// Generation of the image in use: from the slot loaded at boot, advanced by each verified save; the slot is
// generation % 2; 0 = no valid image (defaults).
uint16_t image_generation();
// Loads every default from the flash table into RAM.
void load_defaults();
// Value of setting id for channel ch (ch ignored for global settings). No checks: callers pass valid ids.
float get(uint8_t id, uint8_t ch = 0);
// Checks id/channel (CHANNEL_ALL = every channel for per-channel settings) without reading; returns a Status.
uint8_t check_address(uint8_t id, uint8_t ch, bool allow_all);
// Range-checks and stores a value; returns proto::Status::OK or the refusal code (nothing changes on refusal).
uint8_t set(uint8_t id, uint8_t ch, float value);
// True while an EEPROM save is in progress.
bool saving();
// Starts writing the image; returns BUSY when a save is already running.
uint8_t save_begin();
// Advances the save by at most one written byte; returns true once when the save finished (result in *status).
bool save_step(uint32_t now_ticks, uint8_t* status);
// Size of one slot's image in bytes.
uint16_t image_size();
static_assert(4u * MAX_SLOTS + 8u <= SLOT_BYTES, "a settings image must fit its EEPROM slot");

}  // namespace settings
